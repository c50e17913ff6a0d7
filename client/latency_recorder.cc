#include "client/latency_recorder.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace radarplace::client {

void LatencyRecorder::Add(double seconds) {
  std::lock_guard<std::mutex> lock(mutex_);
  samples_.push_back(seconds);
}

LatencySummary LatencyRecorder::Summarize() const {
  std::vector<double> sorted;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    sorted = samples_;
  }
  std::sort(sorted.begin(), sorted.end());
  LatencySummary s;
  s.count = sorted.size();
  if (sorted.empty()) return s;
  s.mean_s = std::accumulate(sorted.begin(), sorted.end(), 0.0) / sorted.size();
  s.p50_s = NearestRankQuantile(sorted, 0.50);
  s.p90_s = NearestRankQuantile(sorted, 0.90);
  s.p99_s = NearestRankQuantile(sorted, 0.99);
  s.max_s = sorted.back();
  return s;
}

}  // namespace radarplace::client
