#include "client/load_test.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <mutex>
#include <thread>

#include "client/localize_session.h"
#include "client/process_usage.h"
#include "absl/status/status.h"
#include "absl/strings/str_format.h"
#include "nlohmann/json.hpp"

namespace radarplace::client {

namespace {

using Clock = std::chrono::steady_clock;

// Samples the server process every 200 ms while a test runs.
class ServerSampler {
 public:
  explicit ServerSampler(int64_t pid) : pid_(pid) {
    if (pid_ <= 0) return;
    auto u = ReadProcessUsage(pid_);
    if (!u.ok()) return;
    before_ = *u;
    usage_.sampled = true;
    usage_.rss_before = usage_.rss_peak = u->rss_bytes;
    usage_.threads_peak = u->threads;
    start_ = Clock::now();
    thread_ = std::thread([this] {
      while (!stop_.load()) {
        std::this_thread::sleep_for(std::chrono::milliseconds(200));
        Sample();
      }
    });
  }
  ServerUsage Finish() {
    if (!usage_.sampled) return usage_;
    stop_.store(true);
    thread_.join();
    auto u = ReadProcessUsage(pid_);
    if (u.ok()) {
      usage_.rss_after = u->rss_bytes;
      const double wall = std::chrono::duration<double>(Clock::now() - start_).count();
      usage_.cpu_cores = wall > 0 ? (u->cpu_s - before_.cpu_s) / wall : 0;
    }
    return usage_;
  }

 private:
  void Sample() {
    auto u = ReadProcessUsage(pid_);
    if (!u.ok()) return;
    std::lock_guard<std::mutex> lock(mutex_);
    usage_.rss_peak = std::max(usage_.rss_peak, u->rss_bytes);
    usage_.threads_peak = std::max(usage_.threads_peak, u->threads);
  }
  int64_t pid_;
  ProcessUsage before_;
  ServerUsage usage_;
  Clock::time_point start_;
  std::atomic<bool> stop_{false};
  std::mutex mutex_;
  std::thread thread_;
};

// Counts one failed call under its status code.
void CountError(const absl::Status& status, LoadTestReport* report) {
  ++report->failed;
  const std::string code = absl::StatusCodeToString(status.code());
  if (report->errors_by_code[code]++ == 0) report->first_error[code] = std::string(status.message());
}

}  // namespace

LoadTestReport RunLoadTest(const RadarplaceClient& client, const std::vector<StreamItem>& items,
                           const LoadTestOptions& options) {
  LoadTestReport report;
  report.options = options;
  if (items.empty()) return report;
  ServerSampler sampler(options.server_pid);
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
      const StreamItem& item = items[k % items.size()];
      if (item.has_embedding) {
        *request.mutable_embedding() = item.embedding;
      } else {
        *request.mutable_scan() = item.scan;
      }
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
        CountError(response.status(), &report);
      }
    }
  };
  std::vector<std::thread> workers;
  for (int i = 0; i < std::max(1, options.concurrency); ++i) workers.emplace_back(worker);
  for (auto& w : workers) w.join();
  report.wall_s = std::chrono::duration<double>(Clock::now() - start).count();
  report.latency = latency.Summarize();
  report.server = sampler.Finish();
  return report;
}

LoadTestReport RunStreamLoadTest(const RadarplaceClient& client,
                                 const std::vector<StreamItem>& items,
                                 const LoadTestOptions& options) {
  LoadTestReport report;
  report.options = options;
  const int streams = std::max(1, options.streams);
  if (items.empty() || !(options.stream_hz > 0)) return report;
  ServerSampler sampler(options.server_pid);
  LatencyRecorder latency;
  std::mutex mutex;
  const auto period = std::chrono::microseconds(static_cast<int64_t>(1e6 / options.stream_hz));
  const auto start = Clock::now();
  const auto end = start + std::chrono::microseconds(static_cast<int64_t>(options.duration_s * 1e6));
  auto open = [&] {
    auto session = client.OpenLocalizeSession(options.route_id, /*window=*/2, options.top_k,
                                              options.samples);
    std::lock_guard<std::mutex> lock(mutex);
    ++report.streams_opened;
    return session;
  };
  auto vehicle = [&](int v) {
    std::unique_ptr<LocalizeSession> session = open();
    const size_t offset = static_cast<size_t>(v) * items.size() / streams;
    const auto phase = start + period * v / streams;
    for (int64_t k = 0;; ++k) {
      const auto due = phase + period * k;
      // Bounded in wall time too: a vehicle behind schedule does not catch up afterwards.
      if (due >= end || Clock::now() >= end) break;
      const size_t index = (offset + k) % items.size();
      if (index == 0 && k > 0) {
        // The end of the stretch: that drive is over (a stream's scan times only move
        // forward), the vehicle starts another.
        if (absl::Status s = session->Finish(); !s.ok()) {
          std::lock_guard<std::mutex> lock(mutex);
          CountError(s, &report);
          return;
        }
        session = open();
      }
      std::this_thread::sleep_until(due);
      const bool late = Clock::now() - due > period;
      const StreamItem& item = items[index];
      absl::Status sent = item.has_embedding ? session->SendEmbedding(item.embedding, nullptr)
                                             : session->Send(item.scan);
      absl::StatusOr<LocalizeResult> result =
          sent.ok() ? session->Receive() : absl::StatusOr<LocalizeResult>(sent);
      const double seconds = std::chrono::duration<double>(Clock::now() - due).count();
      std::lock_guard<std::mutex> lock(mutex);
      report.late_sends += late;
      if (result.ok()) {
        ++report.ok;
        latency.Add(seconds);
        report.request_bytes += result->request_bytes;
        report.response_bytes += result->response_bytes;
      } else {
        CountError(result.status(), &report);
        return;  // a failed stream is over; the vehicle would reconnect
      }
    }
    if (absl::Status s = session->Finish(); !s.ok()) {
      std::lock_guard<std::mutex> lock(mutex);
      CountError(s, &report);
    }
  };
  std::vector<std::thread> vehicles;
  vehicles.reserve(streams);
  for (int v = 0; v < streams; ++v) vehicles.emplace_back(vehicle, v);
  for (auto& t : vehicles) t.join();
  report.wall_s = std::chrono::duration<double>(Clock::now() - start).count();
  report.latency = latency.Summarize();
  report.server = sampler.Finish();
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
  if (r.options.streams > 0) {
    j["streams"] = {{"vehicles", r.options.streams}, {"hz", r.options.stream_hz},
                    {"opened", r.streams_opened}, {"late_sends", r.late_sends}};
  }
  if (r.server.sampled) {
    j["server"] = {{"cpu_cores", r.server.cpu_cores}, {"rss_before", r.server.rss_before},
                   {"rss_peak", r.server.rss_peak}, {"rss_after", r.server.rss_after},
                   {"threads_peak", r.server.threads_peak}};
    if (r.options.streams > 0) {
      j["server"]["rss_per_stream"] =
          (double(r.server.rss_peak) - double(r.server.rss_before)) / r.options.streams;
    }
  }
  return j.dump(2);
}

std::string LoadTestReportText(const LoadTestReport& r) {
  std::string out = absl::StrFormat(
      "loadtest route '%s': %d %s, %.1f s%s\n"
      "  calls      %d ok, %d failed in %.2f s  ->  %.1f scans/s\n"
      "  latency    p50 %.1f ms   p90 %.1f ms   p99 %.1f ms   max %.1f ms   (mean %.1f ms)\n"
      "  bytes/scan request %d   response %d\n",
      r.options.route_id, r.options.streams > 0 ? r.options.streams : r.options.concurrency,
      r.options.streams > 0 ? "streams" : "workers", r.options.duration_s,
      r.options.streams > 0 ? "" : r.options.rate_qps > 0 ? absl::StrFormat(" at %.1f QPS offered", r.options.rate_qps) : "",
      r.ok, r.failed, r.wall_s, r.throughput_qps(), r.latency.p50_s * 1e3, r.latency.p90_s * 1e3,
      r.latency.p99_s * 1e3, r.latency.max_s * 1e3, r.latency.mean_s * 1e3,
      r.ok ? r.request_bytes / r.ok : 0, r.ok ? r.response_bytes / r.ok : 0);
  if (r.options.streams > 0) {
    out += absl::StrFormat("  streams    %d vehicles at %.2f Hz (%d opened), %d sends over a period late\n",
                           r.options.streams, r.options.stream_hz, r.streams_opened, r.late_sends);
  }
  if (r.server.sampled) {
    out += absl::StrFormat("  server     %.2f cores, RSS %.1f -> peak %.1f MiB (%d threads peak)",
                           r.server.cpu_cores, r.server.rss_before / 1048576.0,
                           r.server.rss_peak / 1048576.0, r.server.threads_peak);
    if (r.options.streams > 0) {
      out += absl::StrFormat(", %.1f KiB per stream",
                             (double(r.server.rss_peak) - double(r.server.rss_before)) /
                                 r.options.streams / 1024.0);
    }
    out += "\n";
  }
  for (const auto& [code, count] : r.errors_by_code) {
    out += absl::StrFormat("  error      %-18s %d   (first: %s)\n", code, count,
                           r.first_error.at(code));
  }
  return out;
}

}  // namespace radarplace::client
