# The non-learned baseline: Scan Context (Kim et al.) on polar radar scans.
radarplace_library(radarplace_baseline
  SOURCES scan_context.cc
  DEPS PUBLIC radarplace_radar absl::status absl::statusor absl::strings Threads::Threads)
