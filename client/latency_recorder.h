// Latency samples and their percentiles, for load tests and localize summaries.
//
// Keeps every sample (a 60 s load test at 1,000 QPS is 60,000 doubles, 480 kB), so
// percentiles are exact rather than bucketed.
// Thread-safe: Add may be called from many threads.
#pragma once

#include <cstdint>
#include <mutex>
#include <vector>

#include "lib/common/quantile.h"

namespace radarplace::client {

struct LatencySummary {
  uint64_t count = 0;
  double mean_s = 0, p50_s = 0, p90_s = 0, p99_s = 0, max_s = 0;
};

class LatencyRecorder {
 public:
  void Add(double seconds);
  LatencySummary Summarize() const;

 private:
  mutable std::mutex mutex_;
  std::vector<double> samples_;
};

using ::radarplace::NearestRankQuantile;  // lib/common/quantile.h

}  // namespace radarplace::client
