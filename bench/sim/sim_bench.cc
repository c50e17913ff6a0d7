// Simulator throughput, side by side: city generation time, then scans per second
// for rendering only, rendering + Oxford PNG encoding, on 1 and on N threads.
//   sim_bench [--scans N] [--threads N] [--preview DIR]
// --preview also writes Cartesian views of a few rendered scans (raw power, no
// contrast stretch) and the world map, for a person to inspect.
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <unistd.h>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "lib/radar/cartesian.h"
#include "lib/radar/oxford_png.h"
#include "lib/sim/random.h"
#include "lib/sim/scenario.h"
#include "lib/sim/world_image.h"

using namespace radarplace;
using Clock = std::chrono::steady_clock;

namespace {

double Seconds(Clock::time_point a) { return std::chrono::duration<double>(Clock::now() - a).count(); }

// CPU seconds of the calling thread: robust to other processes sharing the cores.
double ThreadCpuSeconds() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

// Mean CPU milliseconds per scan on this thread: rendering, then PNG encoding.
void CpuPerScan(const sim::City& city, const sim::ForayPlan& plan, const sim::RadarModel& model, int n,
                const std::string& png_dir, double* render_ms, double* png_ms) {
  sim::RadarModel::Buffers buffers;
  double render = 0, png = 0;
  for (int k = 0; k < n; ++k) {
    const double t0 = ThreadCpuSeconds();
    const auto scan = model.Render(city, plan.scene, plan.drive, plan.SweepStartUs(k, model),
                                   sim::DeriveSeed(plan.seed, k), &buffers);
    const double t1 = ThreadCpuSeconds();
    auto s = radar::WriteOxfordScan(png_dir + "/" + std::to_string(scan.timestamp_us) + ".png", scan);
    if (!s.ok()) std::fprintf(stderr, "%s\n", std::string(s.message()).c_str());
    render += t1 - t0;
    png += ThreadCpuSeconds() - t1;
  }
  *render_ms = 1e3 * render / n;
  *png_ms = 1e3 * png / n;
}

// Renders scans [0, n) of `plan` on `threads` threads; optionally writes PNGs into dir.
double Run(const sim::City& city, const sim::ForayPlan& plan, const sim::RadarModel& model, int n, int threads,
           const std::string& png_dir) {
  std::atomic<int> next{0};
  const auto t0 = Clock::now();
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t) {
    pool.emplace_back([&]() {
      sim::RadarModel::Buffers buffers;
      for (int k; (k = next.fetch_add(1)) < n;) {
        const auto scan = model.Render(city, plan.scene, plan.drive, plan.SweepStartUs(k, model),
                                       sim::DeriveSeed(plan.seed, k), &buffers);
        if (!png_dir.empty()) {
          auto s = radar::WriteOxfordScan(png_dir + "/" + std::to_string(scan.timestamp_us) + ".png", scan);
          if (!s.ok()) std::fprintf(stderr, "%s\n", std::string(s.message()).c_str());
        }
      }
    });
  }
  for (auto& t : pool) t.join();
  return n / Seconds(t0);
}

}  // namespace

int main(int argc, char** argv) {
  int scans = 40;
  int threads = std::max(1u, std::thread::hardware_concurrency());
  std::string preview;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--scans") scans = std::atoi(argv[i + 1]);
    else if (a == "--threads") threads = std::atoi(argv[i + 1]);
    else if (a == "--preview") preview = argv[i + 1];
  }
  auto preset = sim::PresetByName("demo");
  auto t0 = Clock::now();
  const sim::City city = sim::MakeCity(*preset, 1);
  const double city_s = Seconds(t0);
  const sim::RadarModel model{sim::RadarConfig{}};
  t0 = Clock::now();
  const auto plans = sim::PlanForays(city, *preset, 1, model);
  const double plan_s = Seconds(t0);
  const sim::ForayPlan& plan = plans[plans.size() - 2];  // the map foray
  scans = std::min(scans, plan.num_scans);

  const std::string tmp = std::filesystem::temp_directory_path() / ("sim_bench_" + std::to_string(getpid()));
  std::filesystem::create_directories(tmp);
  const double r1 = Run(city, plan, model, scans, 1, "");
  const double r1p = Run(city, plan, model, scans, 1, tmp);
  const double rn = Run(city, plan, model, scans, threads, "");
  const double rnp = Run(city, plan, model, scans, threads, tmp);
  double render_ms = 0, png_ms = 0;
  CpuPerScan(city, plan, model, scans, tmp, &render_ms, &png_ms);
  std::filesystem::remove_all(tmp);
  std::printf("city generation (1.5 km, 0.25 m grid): %.2f s; planning %zu forays: %.2f s\n", city_s, plans.size(), plan_s);
  std::printf("%-28s %10s %10s %8s\n", "scans/s (Oxford 400x3768)", "1 thread", "threads", "ratio");
  std::printf("%-28s %10.1f %10.1f %8.2f\n", "render", r1, rn, rn / r1);
  std::printf("%-28s %10.1f %10.1f %8.2f\n", "render + PNG", r1p, rnp, rnp / r1p);
  std::printf("%-28s %9.0f%%\n", "PNG share of 1-thread time", 100.0 * (1.0 - r1p / r1));
  std::printf("CPU per scan: render %.1f ms + PNG %.1f ms = %.1f ms -> %.1f scans/s on 2 idle cores\n", render_ms,
              png_ms, render_ms + png_ms, 2000.0 / (render_ms + png_ms));
  std::printf("threads = %d; demo preset = %d scans -> about %.0f s of rendering\n", threads,
              3 * preset->train_scans + 2 * preset->test_scans,
              (3 * preset->train_scans + 2 * preset->test_scans) / rnp);

  if (!preview.empty()) {
    std::filesystem::create_directories(preview);
    radar::CartesianGeometry geometry;
    geometry.width = 1000;
    geometry.metres_per_pixel = 0.3;
    sim::RadarModel::Buffers buffers;
    for (int k : {0, plan.num_scans / 3, plan.num_scans / 2}) {
      const auto scan = model.Render(city, plan.scene, plan.drive, plan.SweepStartUs(k, model),
                                     sim::DeriveSeed(plan.seed, k), &buffers);
      radar::PolarToCartesian p2c(geometry, scan.num_azimuths(), scan.num_bins, scan.range_resolution_m,
                                  scan.azimuths_rad[0], scan.azimuths_rad[1] - scan.azimuths_rad[0]);
      const auto cart = p2c.Convert(scan);
      cv::Mat img(geometry.width, geometry.width, CV_8UC1);
      for (int i = 0; i < geometry.width * geometry.width; ++i) img.data[i] = static_cast<uint8_t>(cart[i] * 255.0f + 0.5f);
      cv::imwrite(preview + "/cartesian_" + std::to_string(k) + ".png", img);
      // What the network sees (the paper's 256 px at 0.5 m).
      radar::CartesianGeometry paper;
      radar::PolarToCartesian p2c_paper(paper, scan.num_azimuths(), scan.num_bins, scan.range_resolution_m,
                                        scan.azimuths_rad[0], scan.azimuths_rad[1] - scan.azimuths_rad[0]);
      const auto small = p2c_paper.Convert(scan);
      cv::Mat small_img(paper.width, paper.width, CV_8UC1);
      for (int i = 0; i < paper.width * paper.width; ++i) small_img.data[i] = static_cast<uint8_t>(small[i] * 255.0f + 0.5f);
      cv::imwrite(preview + "/network_" + std::to_string(k) + ".png", small_img);
      // The city around the sensor in the same frame (ahead up), for comparison.
      const sim::DrivePose pose = plan.drive.PoseAt(scan.timestamp_us);
      cv::Mat world(geometry.width, geometry.width, CV_8UC1);
      const double half = (geometry.width / 2 - 0.5) * geometry.metres_per_pixel;
      for (int i = 0; i < geometry.width; ++i) {
        for (int j = 0; j < geometry.width; ++j) {
          const double x = half - i * geometry.metres_per_pixel, y = -half + j * geometry.metres_per_pixel;
          const sim::Vec2 p = pose.position + sim::Direction(pose.yaw) * x + sim::RightOf(sim::Direction(pose.yaw)) * y;
          world.at<uint8_t>(i, j) = static_cast<uint8_t>(20 * static_cast<int>(city.grid().MaterialAt(p)));
        }
      }
      cv::imwrite(preview + "/world_" + std::to_string(k) + ".png", world);
      cv::Mat polar(scan.num_azimuths(), scan.num_bins, CV_8UC1, const_cast<uint8_t*>(scan.power.data()));
      cv::imwrite(preview + "/polar_" + std::to_string(k) + ".png", polar);
    }
    // The same place in the map and in the query (other season, other traffic, other lane
    // or direction): nearest query scan to a few map scans, side by side.
    const sim::ForayPlan& query = plans.back();
    radar::CartesianGeometry pair_geometry;
    pair_geometry.width = 600;
    pair_geometry.metres_per_pixel = 0.3;
    for (int k : {plan.num_scans / 4, plan.num_scans / 2, 7 * plan.num_scans / 10}) {
      const sim::Vec2 at = plan.drive.PoseAt(plan.SweepStartUs(k, model) + model.SweepUs() / 2).position;
      for (bool reversed_only : {false, true}) {
        int best = -1;
        double best_d = 1e30;
        for (int q = 0; q < query.num_scans; ++q) {
          const int64_t t = query.SweepStartUs(q, model) + model.SweepUs() / 2;
          if (reversed_only && query.drive.SegmentAt(t) != sim::DriveSegment::kReversed) continue;
          const double d = (query.drive.PoseAt(t).position - at).Norm();
          if (d < best_d) {
            best_d = d;
            best = q;
          }
        }
        if (best < 0 || best_d > 10) continue;
        cv::Mat pair(pair_geometry.width, 2 * pair_geometry.width + 8, CV_8UC1, cv::Scalar(255));
        int side = 0;
        for (const auto* p : {&plan, &query}) {
          const int idx = p == &plan ? k : best;
          const auto scan = model.Render(city, p->scene, p->drive, p->SweepStartUs(idx, model),
                                         sim::DeriveSeed(p->seed, idx), &buffers);
          radar::PolarToCartesian p2c(pair_geometry, scan.num_azimuths(), scan.num_bins, scan.range_resolution_m);
          const auto cart = p2c.Convert(scan);
          for (int i = 0; i < pair_geometry.width; ++i) {
            for (int j = 0; j < pair_geometry.width; ++j) {
              pair.at<uint8_t>(i, side * (pair_geometry.width + 8) + j) =
                  static_cast<uint8_t>(cart[i * pair_geometry.width + j] * 255.0f + 0.5f);
            }
          }
          ++side;
        }
        const std::string name = std::string(reversed_only ? "/map_vs_reversed_query_" : "/map_vs_query_") + std::to_string(k) + ".png";
        cv::imwrite(preview + name, pair);
        std::printf("map scan %d vs %squery scan %d: %.1f m apart -> %s\n", k, reversed_only ? "reversed " : "", best,
                    best_d, name.c_str() + 1);
      }
    }
    auto s = sim::WriteWorldImage(preview + "/world.png", city, plans);
    if (!s.ok()) std::fprintf(stderr, "%s\n", std::string(s.message()).c_str());
    std::printf("previews in %s\n", preview.c_str());
  }
  return 0;
}
