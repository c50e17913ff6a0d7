// CPU time and resident memory of a local process (the server under a loopback load
// test), read from /proc/<pid>. A load test samples it before, during and after its
// run to report the server's cores used and RSS growth beside its own latencies.
// Linux only; errors name the file read.
#pragma once

#include <cstdint>
#include <string>

#include "absl/status/statusor.h"

namespace radarplace::client {

struct ProcessUsage {
  double cpu_s = 0;         // user + system time so far
  uint64_t rss_bytes = 0;   // resident set size now
  int threads = 0;
};

absl::StatusOr<ProcessUsage> ReadProcessUsage(int64_t pid);

}  // namespace radarplace::client
