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
  // Streams (RunStreamLoadTest): vehicles, each one LocalizeStream sending a scan
  // every 1/stream_hz s, replaying the prepared scans in order from its own offset.
  int streams = 0;
  double stream_hz = 4.0;
  // A local server's pid (loopback tests): its CPU and RSS are sampled (0 = not).
  int64_t server_pid = 0;
};

// What the server process used during the test (when LoadTestOptions::server_pid).
struct ServerUsage {
  bool sampled = false;
  double cpu_cores = 0;        // CPU seconds used / wall seconds
  uint64_t rss_before = 0;     // bytes, before the first call
  uint64_t rss_peak = 0;       // highest sample during the test
  uint64_t rss_after = 0;
  int threads_peak = 0;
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
  uint64_t streams_opened = 0;                      // streams: sessions that ran
  uint64_t late_sends = 0;                          // streams: sends > 1 period late
  ServerUsage server;
  double throughput_qps() const { return wall_s > 0 ? ok / wall_s : 0; }
};

// What a call or a stream sends per scan: a scan, or its precomputed family (then the
// test measures the map service alone: search, and on streams the sequence filter).
struct StreamItem {
  v1::Scan scan;
  v1::Embedding embedding;
  bool has_embedding = false;
};

// Unary LocalizeScan callers. `items` must be non-empty; they are reused round-robin.
LoadTestReport RunLoadTest(const RadarplaceClient& client, const std::vector<StreamItem>& items,
                           const LoadTestOptions& options);

// options.streams vehicles, started evenly over one period so their sends interleave;
// latency is from each scan's due time to its result (queueing included). `items` are
// a contiguous stretch of a foray; vehicle v starts at item v·|items|/streams and, at
// the stretch's end, finishes its stream and opens a new one from the start (a new drive).
LoadTestReport RunStreamLoadTest(const RadarplaceClient& client,
                                 const std::vector<StreamItem>& items,
                                 const LoadTestOptions& options);

std::string LoadTestReportJson(const LoadTestReport& report);
std::string LoadTestReportText(const LoadTestReport& report);

}  // namespace radarplace::client
