radarplace_test(baseline_test
  SOURCES scan_context_test.cc
  DEPS radarplace_baseline
  LABELS unit)
