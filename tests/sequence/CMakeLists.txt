radarplace_test(sequence_test
  SOURCES route_model_test.cc sequence_filter_test.cc
  DEPS radarplace_sequence
  LABELS unit)
