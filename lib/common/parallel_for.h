// A parallel loop for batch work (converting scans, rendering): fn(i) for every i in
// [0, n) on up to `threads` threads, the calling thread among them. The first error
// stops the hand-out of further indices and is returned once all threads are done.
#pragma once

#include <cstdint>
#include <functional>

#include "absl/status/status.h"

namespace radarplace {

absl::Status ParallelFor(int64_t n, int threads, const std::function<absl::Status(int64_t)>& fn);

}  // namespace radarplace
