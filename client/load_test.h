// A bounded, self-stopping load test of LocalizeScan.
//
// `concurrency` workers each keep one call in flight, cycling through a fixed set
// of prepared scans, until `duration_s` has passed; calls in flight then finish (each
// bounded by the connection's deadline) and the test ends. With `rate_qps` > 0 the
// test is open-loop: call k is due at start + k/rate, and its latency is measured
// from when it was due, not when a worker got to it, so a slow server's queueing
// shows in the percentiles instead of silently lowering the offered load.
//
// Thread-safe: RunLoadTest may be called from any thread; it blocks until done.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "client/latency_recorder.h"
#include "client/radarplace_client.h"

namespace radarplace::client {

struct LoadTestOptions {
  std::string route_id;
  int concurrency = 4;
  double duration_s = 10.0;
  double rate_qps = 0.0;   // 0: closed loop, as fast as the workers go
  uint32_t top_k = 5;
  uint32_t samples = 0;    // T; 0 = model default
};

struct LoadTestReport {
  LoadTestOptions options;
  double wall_s = 0;
  uint64_t ok = 0;
  uint64_t failed = 0;
  std::map<std::string, uint64_t> errors_by_code;   // "UNAVAILABLE" → count
  std::map<std::string, std::string> first_error;   // code → first message seen
  LatencySummary latency;                           // successful calls only
  uint64_t request_bytes = 0;                       // successful calls, serialised
  uint64_t response_bytes = 0;
  double throughput_qps() const { return wall_s > 0 ? ok / wall_s : 0; }
};

// `scans` must be non-empty; they are reused round-robin.
LoadTestReport RunLoadTest(const RadarplaceClient& client, const std::vector<v1::Scan>& scans,
                           const LoadTestOptions& options);

std::string LoadTestReportJson(const LoadTestReport& report);
std::string LoadTestReportText(const LoadTestReport& report);

}  // namespace radarplace::client
