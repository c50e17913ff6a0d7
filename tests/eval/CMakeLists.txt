radarplace_test(eval_test
  SOURCES metrics_test.cc
  DEPS radarplace_eval
  LABELS unit)
