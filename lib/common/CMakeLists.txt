radarplace_library(radarplace_common
  SOURCES arg_parser.cc env.cc fault_injecting_env.cc parallel_for.cc progress.cc quantile.cc
          openmp_wait.cc system_memory.cc
  DEPS PUBLIC absl::status absl::statusor absl::strings absl::str_format)
