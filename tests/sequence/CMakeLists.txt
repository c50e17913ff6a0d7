radarplace_test(sequence_test
  SOURCES route_model_test.cc sequence_filter_test.cc sequence_filter_turns_test.cc
          sequence_filter_input_test.cc
  DEPS radarplace_sequence
  LABELS unit)
