#include "client/load_test.h"

#include <atomic>
#include <chrono>
#include <thread>

#include "absl/status/status.h"
#include "absl/strings/str_format.h"
#include "nlohmann/json.hpp"

namespace radarplace::client {

LoadTestReport RunLoadTest(const RadarplaceClient& client, const std::vector<v1::Scan>& scans,
                           const LoadTestOptions& options) {
  using Clock = std::chrono::steady_clock;
  LoadTestReport report;
  report.options = options;
  if (scans.empty()) return report;
  LatencyRecorder latency;
  std::mutex mutex;  // guards the report's counters and maps
  std::atomic<uint64_t> next_call{0};
  const auto start = Clock::now();
  const auto end = start + std::chrono::microseconds(static_cast<int64_t>(options.duration_s * 1e6));
  auto worker = [&] {
    v1::LocalizeRequest request;
    request.set_route_id(options.route_id);
    request.set_top_k(options.top_k);
    request.set_samples(options.samples);
    while (true) {
      const uint64_t k = next_call.fetch_add(1);
      Clock::time_point due = Clock::now();
      if (options.rate_qps > 0) {
        due = start + std::chrono::microseconds(static_cast<int64_t>(k * 1e6 / options.rate_qps));
        if (due >= end) return;
        std::this_thread::sleep_until(due);
      } else if (due >= end) {
        return;
      }
      *request.mutable_scan() = scans[k % scans.size()];
      size_t sent = 0, received = 0;
      auto response = client.LocalizeScan(request, &sent, &received);
      const double seconds = std::chrono::duration<double>(Clock::now() - due).count();
      std::lock_guard<std::mutex> lock(mutex);
      if (response.ok()) {
        ++report.ok;
        latency.Add(seconds);
        report.request_bytes += sent;
        report.response_bytes += received;
      } else {
        ++report.failed;
        const std::string code = absl::StatusCodeToString(response.status().code());
        if (report.errors_by_code[code]++ == 0) {
          report.first_error[code] = std::string(response.status().message());
        }
      }
    }
  };
  std::vector<std::thread> workers;
  for (int i = 0; i < std::max(1, options.concurrency); ++i) workers.emplace_back(worker);
  for (auto& w : workers) w.join();
  report.wall_s = std::chrono::duration<double>(Clock::now() - start).count();
  report.latency = latency.Summarize();
  return report;
}

std::string LoadTestReportJson(const LoadTestReport& r) {
  nlohmann::json j;
  j["route_id"] = r.options.route_id;
  j["concurrency"] = r.options.concurrency;
  j["duration_s"] = r.options.duration_s;
  j["rate_qps"] = r.options.rate_qps;
  j["wall_s"] = r.wall_s;
  j["ok"] = r.ok;
  j["failed"] = r.failed;
  j["throughput_qps"] = r.throughput_qps();
  j["latency_ms"] = {{"mean", r.latency.mean_s * 1e3}, {"p50", r.latency.p50_s * 1e3},
                     {"p90", r.latency.p90_s * 1e3},   {"p99", r.latency.p99_s * 1e3},
                     {"max", r.latency.max_s * 1e3}};
  j["errors_by_code"] = r.errors_by_code;
  j["first_error"] = r.first_error;
  j["bytes_per_call"] = {{"request", r.ok ? r.request_bytes / r.ok : 0},
                         {"response", r.ok ? r.response_bytes / r.ok : 0}};
  return j.dump(2);
}

std::string LoadTestReportText(const LoadTestReport& r) {
  std::string out = absl::StrFormat(
      "loadtest route '%s': %d workers, %.1f s%s\n"
      "  calls      %d ok, %d failed in %.2f s  ->  %.1f scans/s\n"
      "  latency    p50 %.1f ms   p90 %.1f ms   p99 %.1f ms   max %.1f ms   (mean %.1f ms)\n"
      "  bytes/scan request %d   response %d\n",
      r.options.route_id, r.options.concurrency, r.options.duration_s,
      r.options.rate_qps > 0 ? absl::StrFormat(" at %.1f QPS offered", r.options.rate_qps) : "",
      r.ok, r.failed, r.wall_s, r.throughput_qps(), r.latency.p50_s * 1e3, r.latency.p90_s * 1e3,
      r.latency.p99_s * 1e3, r.latency.max_s * 1e3, r.latency.mean_s * 1e3,
      r.ok ? r.request_bytes / r.ok : 0, r.ok ? r.response_bytes / r.ok : 0);
  for (const auto& [code, count] : r.errors_by_code) {
    out += absl::StrFormat("  error      %-18s %d   (first: %s)\n", code, count,
                           r.first_error.at(code));
  }
  return out;
}

}  // namespace radarplace::client
