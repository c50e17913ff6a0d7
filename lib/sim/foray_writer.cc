#include "lib/sim/foray_writer.h"

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <thread>

#include "absl/strings/str_cat.h"
#include "lib/common/env.h"
#include "absl/strings/str_format.h"
#include "lib/common/progress.h"
#include "lib/radar/oxford_png.h"
#include "lib/sim/random.h"

namespace radarplace::sim {
namespace fs = std::filesystem;

namespace {

absl::Status EnsureDir(const std::string& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) return absl::InternalError(absl::StrCat("cannot create directory ", dir, ": ", ec.message()));
  return absl::OkStatus();
}

absl::Status WriteText(const std::string& path, const std::string& text) {
  return Env::Default()->WriteFileAtomically(path, text);
}

}  // namespace

absl::Status WriteInsCsv(const std::string& path, const Drive& drive) {
  std::string text =
      "timestamp,ins_status,latitude,longitude,altitude,northing,easting,down,utm_zone,"
      "velocity_north,velocity_east,velocity_down,roll,pitch,yaw\n";
  text.reserve(text.size() + drive.poses().size() * 170);
  // Latitude/longitude by a local linearisation about the origin (51.7547 N, 1.2589 W):
  // good to centimetres over the city, and the pipeline uses northing/easting anyway.
  constexpr double kLat0 = 51.7547, kLon0 = -1.2589;
  constexpr double kMetresPerDegLat = 111250.0;
  const double metres_per_deg_lon = 111320.0 * std::cos(kLat0 * kPi / 180.0);
  for (const auto& p : drive.poses()) {
    const double northing = kUtmNorthingOrigin + p.position.x;
    const double easting = kUtmEastingOrigin + p.position.y;
    const double lat = kLat0 + p.position.x / kMetresPerDegLat;
    const double lon = kLon0 + p.position.y / metres_per_deg_lon;
    const double altitude = 110.0 + 0.002 * p.position.x;
    absl::StrAppendFormat(&text, "%d,INS_SOLUTION_GOOD,%.9f,%.9f,%.4f,%.6f,%.6f,%.4f,30U,%.6f,%.6f,%.6f,%.6f,%.6f,%.7f\n",
                          p.timestamp_us, lat, lon, altitude, northing, easting, -altitude,
                          p.speed * std::cos(p.yaw), p.speed * std::sin(p.yaw), 0.0, 0.0, 0.0, p.yaw);
  }
  return WriteText(path, text);
}

absl::Status WriteForayGroundTruth(const std::string& dir, const ForayPlan& plan) {
  if (auto s = EnsureDir(dir + "/radar"); !s.ok()) return s;
  if (auto s = EnsureDir(dir + "/gps"); !s.ok()) return s;
  return WriteInsCsv(dir + "/gps/ins.csv", plan.drive);
}

absl::Status WriteForayIndex(const std::string& dir, const ForayPlan& plan, const RadarModel& model) {
  std::string stamps;
  for (int k = 0; k < plan.num_scans; ++k) {
    absl::StrAppend(&stamps, plan.SweepStartUs(k, model) + model.SweepUs() / 2, " 0\n");
  }
  return WriteText(dir + "/radar.timestamps", stamps);
}

absl::Status WriteForayScan(const std::string& dir, const ForayPlan& plan, int k, const City& city,
                            const RadarModel& model, RadarModel::Buffers* buffers) {
  const radar::PolarScan scan =
      model.Render(city, plan.scene, plan.drive, plan.SweepStartUs(k, model), DeriveSeed(plan.seed, k), buffers);
  return radar::WriteOxfordScan(absl::StrCat(dir, "/radar/", scan.timestamp_us, ".png"), scan);
}

absl::Status WriteForays(const std::string& out_dir, const std::vector<ForayPlan>& plans,
                         const City& city, const RadarModel& model, int threads, bool show_progress) {
  std::vector<std::pair<int, int>> jobs;  // (plan, scan)
  for (size_t p = 0; p < plans.size(); ++p) {
    if (auto s = WriteForayGroundTruth(out_dir + "/" + plans[p].name, plans[p]); !s.ok()) return s;
    for (int k = 0; k < plans[p].num_scans; ++k) jobs.push_back({static_cast<int>(p), k});
  }
  std::atomic<size_t> next{0};
  std::atomic<size_t> done{0};
  std::mutex error_mutex;
  absl::Status first_error;
  std::atomic<bool> failed{false};
  auto worker = [&]() {
    RadarModel::Buffers buffers;
    while (true) {
      const size_t j = next.fetch_add(1);
      if (j >= jobs.size()) break;
      const ForayPlan& plan = plans[jobs[j].first];
      absl::Status s = WriteForayScan(out_dir + "/" + plan.name, plan, jobs[j].second, city, model, &buffers);
      if (!s.ok()) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (first_error.ok()) first_error = s;
        failed.store(true);
        next.store(jobs.size());
      }
      done.fetch_add(1);
    }
  };
  const int n = std::max(1, threads);
  std::vector<std::thread> pool;
  for (int t = 0; t < n; ++t) pool.emplace_back(worker);
  if (show_progress) {
    Progress progress("simulate", static_cast<int64_t>(jobs.size()), "scans");
    while (done.load() < jobs.size() && !failed.load()) {
      progress.Update(static_cast<int64_t>(done.load()));
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    for (auto& t : pool) t.join();
    progress.Finish(absl::StrFormat("%.1f scans/s", progress.rate()));
  } else {
    for (auto& t : pool) t.join();
  }
  if (!first_error.ok()) return first_error;
  for (const auto& plan : plans) {
    if (auto s = WriteForayIndex(out_dir + "/" + plan.name, plan, model); !s.ok()) return s;
  }
  return absl::OkStatus();
}

}  // namespace radarplace::sim
