radarplace_library(radarplace_common
  SOURCES arg_parser.cc progress.cc system_memory.cc
  DEPS PUBLIC absl::status absl::statusor absl::strings absl::str_format)
