# Evaluation: the paper's metrics, figures, reports and foray embedding helpers.
radarplace_library(radarplace_eval
  SOURCES metrics.cc
  DEPS PUBLIC radarplace_place absl::status absl::statusor absl::strings)
