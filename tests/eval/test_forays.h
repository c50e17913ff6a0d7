// Tiny hand-made Oxford-layout forays for the evaluation tests: a world of point
// landmarks seen by a 400-azimuth radar (80 m range) from given poses, plus a
// deterministic fake embedder that pools the Cartesian image.
#pragma once

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include "gtest/gtest.h"

#include "absl/strings/str_cat.h"
#include "lib/model/embedder.h"
#include "lib/radar/ground_truth.h"
#include "lib/radar/oxford_png.h"
#include "lib/radar/polar_scan.h"

namespace radarplace::eval::testing {

struct Landmark {
  double x, y, power;
};

inline std::vector<Landmark> MakeWorld(uint32_t seed, int count = 400) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> ux(-80, 380), uy(-60, 60), up(120, 255);
  std::vector<Landmark> w;
  for (int i = 0; i < count; ++i) w.push_back({ux(rng), uy(rng), up(rng)});
  return w;
}

inline radar::PolarScan RenderScan(const std::vector<Landmark>& world, const radar::Pose2D& pose,
                                   int64_t ts, uint32_t noise_seed) {
  // Oxford PNGs carry no range resolution: readers assume the SDK's 0.0432 m per bin.
  constexpr int kA = 400, kB = 1852;  // 80 m
  constexpr double kRes = radar::kOxfordRangeResolutionM;
  radar::PolarScan scan = radar::MakeEmptyScan(kA, kB, kRes, ts);
  std::mt19937 rng(noise_seed);
  std::uniform_int_distribution<int> noise(0, 6);
  for (auto& v : scan.power) v = static_cast<uint8_t>(noise(rng));
  for (const Landmark& l : world) {
    const double dx = l.x - pose.x, dy = l.y - pose.y;
    const double rx = std::cos(pose.yaw) * dx + std::sin(pose.yaw) * dy;
    const double ry = -std::sin(pose.yaw) * dx + std::cos(pose.yaw) * dy;
    const double r = std::hypot(rx, ry);
    if (r >= kB * kRes - 1) continue;
    double theta = std::atan2(ry, rx);
    if (theta < 0) theta += 2 * M_PI;
    const int a0 = static_cast<int>(theta / (2 * M_PI) * kA), b0 = static_cast<int>(r / kRes);
    // Blobs a few metres across, so the coarse Cartesian grid samples them reliably.
    for (int da = -3; da <= 3; ++da) {
      for (int db = -36; db <= 36; db += 1) {
        const int a = ((a0 + da) % kA + kA) % kA, b = b0 + db;
        if (b < 0 || b >= kB) continue;
        const double v = l.power * std::exp(-0.5 * (da * da / 2.0 + db * db / 300.0));
        scan.row(a)[b] = static_cast<uint8_t>(std::min(255.0, scan.row(a)[b] + v));
      }
    }
  }
  return scan;
}

// Writes DIR/radar.timestamps, DIR/radar/<ts>.png and DIR/gps/ins.csv (northing = x,
// easting = y, yaw) for scans taken at `poses`, 0.25 s apart from `t0_us`.
inline void WriteForay(const std::string& dir, const std::vector<Landmark>& world,
                       const std::vector<radar::Pose2D>& poses, int64_t t0_us, uint32_t seed) {
  std::filesystem::create_directories(dir + "/radar");
  std::filesystem::create_directories(dir + "/gps");
  std::ofstream index(dir + "/radar.timestamps");
  std::ofstream ins(dir + "/gps/ins.csv");
  ins << "timestamp,ins_status,latitude,longitude,altitude,northing,easting,down,utm_zone,"
         "velocity_north,velocity_east,velocity_down,roll,pitch,yaw\n";
  for (size_t k = 0; k < poses.size(); ++k) {
    const int64_t ts = t0_us + static_cast<int64_t>(k) * 250000;
    index << ts << " 1\n";
    auto s = radar::WriteOxfordScan(absl::StrCat(dir, "/radar/", ts, ".png"),
                                    RenderScan(world, poses[k], ts, seed + k));
    if (!s.ok()) std::fprintf(stderr, "WriteForay: %s\n", std::string(s.message()).c_str());
    ins << ts << ",INS_SOLUTION_GOOD,0,0,0," << poses[k].x << ',' << poses[k].y << ",0,30U,0,0,0,0,0,"
        << poses[k].yaw << "\n";
  }
}

// Map: 30 scans 10 m apart heading +x. Query: 20 scans along the same road 1.5 m to the
// side (teach-and-repeat), then 10 scans driving back (yaw π) over the first 100 m, 2 m from map scans.
inline void WriteMapAndQuery(const std::string& root, uint32_t seed = 5) {
  const auto world = MakeWorld(seed);
  std::vector<radar::Pose2D> map, query;
  for (int k = 0; k < 30; ++k) map.push_back({10.0 * k, 0, 0});
  for (int k = 0; k < 20; ++k) query.push_back({10.0 * k + 3, 1.5, 0.02});
  for (int k = 0; k < 10; ++k) query.push_back({92.0 - 10.0 * k, -2.0, M_PI - 0.03});
  WriteForay(root + "/map", world, map, 1'500'000'000'000'000, 100);
  WriteForay(root + "/query", world, query, 1'500'000'100'000'000, 900);
}

// Deterministic stand-in for a trained model: 8×8 average pooling of a 64×64 image at
// 2 m/px (so the 128 m square) → 64-d, centred and L2-normalised; the "family" is the same vector
// with a fixed small variance.
class PoolingEmbedder : public model::Embedder {
 public:
  PoolingEmbedder() {
    info_.model_id = "pooling-test";
    info_.backbone = "test";
    info_.width = 64;
    info_.metres_per_pixel = 2.0;
    info_.dim = 64;
  }
  const model::ModelInfo& info() const override { return info_; }
  absl::StatusOr<std::vector<model::EmbeddingFamily>> Embed(
      const float* images, int n, const model::EmbedOptions& options) override {
    std::vector<model::EmbeddingFamily> out(n);
    for (int i = 0; i < n; ++i) {
      std::vector<float> v(64, 0.0f);
      const float* img = images + static_cast<size_t>(i) * 64 * 64;
      for (int r = 0; r < 64; ++r)
        for (int c = 0; c < 64; ++c) v[(r / 8) * 8 + c / 8] += img[r * 64 + c];
      // Centred, so the noise floor common to every cell does not dominate the cosine.
      double mean = 0;
      for (float x : v) mean += x / 64.0;
      double nn = 0;
      for (float& x : v) {
        x -= static_cast<float>(mean);
        nn += double(x) * x;
      }
      for (float& x : v) x = nn > 0 ? static_cast<float>(x / std::sqrt(nn)) : 0.125f;
      out[i].deterministic = v;
      if (!options.deterministic_only) {
        out[i].mean = v;
        out[i].variance.assign(64, 1e-3f);
        out[i].samples = options.samples > 0 ? options.samples : 24;
      }
    }
    return out;
  }

 private:
  model::ModelInfo info_;
};

}  // namespace radarplace::eval::testing

namespace radarplace::eval::testing {
// WriteMapAndQuery once per machine (rendering is the slow part, and CTest runs every
// test in its own process): a fixed folder under the test temp dir, written under an
// flock and marked complete. Callers that change the folders copy them first.
inline const std::string& CachedMapAndQuery() {
  static const std::string* root = [] {
    auto* r = new std::string(::testing::TempDir() + "/radarplace_eval_forays_v1");
    const std::string lock_path = *r + ".lock", done = *r + "/complete";
    const int fd = ::open(lock_path.c_str(), O_CREAT | O_RDWR, 0644);
    if (fd >= 0) ::flock(fd, LOCK_EX);
    if (!std::filesystem::exists(done)) {
      std::filesystem::remove_all(*r);
      WriteMapAndQuery(*r);
      std::ofstream(done) << "ok\n";
    }
    if (fd >= 0) ::close(fd);  // releases the lock
    return r;
  }();
  return *root;
}
}  // namespace radarplace::eval::testing
