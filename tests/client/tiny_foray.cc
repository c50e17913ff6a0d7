#include "tests/client/tiny_foray.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include "absl/strings/str_cat.h"
#include "lib/radar/oxford_png.h"
#include "lib/radar/polar_scan.h"

namespace radarplace::client::testing {

std::vector<radar::Pose2D> StraightDrive(double start_m, double step_m, int count,
                                         double lateral_m, double yaw) {
  std::vector<radar::Pose2D> poses;
  for (int i = 0; i < count; ++i) poses.push_back({start_m + i * step_m, lateral_m, yaw});
  return poses;
}

namespace {

struct Reflector {
  double x, y;
  int strength;
};

// The same street for every foray: reflectors on both sides, irregularly spaced.
std::vector<Reflector> Street() {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> along(-40, 200), side(4, 14), strength(120, 255);
  std::vector<Reflector> out;
  for (int i = 0; i < 260; ++i) {
    const double y = (i % 2 ? 1 : -1) * side(rng);
    out.push_back({along(rng), y, static_cast<int>(strength(rng))});
  }
  return out;
}

}  // namespace

absl::Status WriteTinyForay(const std::string& dir, const std::vector<radar::Pose2D>& poses,
                            int64_t first_timestamp_us) {
  std::error_code ec;
  std::filesystem::create_directories(dir + "/radar", ec);
  std::filesystem::create_directories(dir + "/gps", ec);
  if (ec) return absl::InternalError(absl::StrCat(dir, ": ", ec.message()));
  const std::vector<Reflector> street = Street();
  std::ofstream index(dir + "/radar.timestamps");
  std::ofstream ins(dir + "/gps/ins.csv");
  ins << "timestamp,ins_status,latitude,longitude,altitude,northing,easting,down,utm_zone,"
         "velocity_north,velocity_east,velocity_down,roll,pitch,yaw\n";
  for (size_t k = 0; k < poses.size(); ++k) {
    const int64_t ts = first_timestamp_us + static_cast<int64_t>(k) * 250'000;
    radar::PolarScan scan = radar::MakeEmptyScan(kTinyAzimuths, kTinyBins,
                                                 radar::kOxfordRangeResolutionM, ts);
    for (int a = 0; a < kTinyAzimuths; ++a) scan.azimuth_timestamps_us[a] = ts + a * 625;
    const radar::Pose2D& p = poses[k];
    for (const Reflector& r : street) {
      const double dx = r.x - p.x, dy = r.y - p.y;
      // Into the sensor frame: x ahead, y to the right (clockwise azimuths).
      const double ahead = std::cos(p.yaw) * dx + std::sin(p.yaw) * dy;
      const double right = std::sin(p.yaw) * dx - std::cos(p.yaw) * dy;
      const double range = std::hypot(ahead, right);
      const int bin = static_cast<int>(range / radar::kOxfordRangeResolutionM);
      if (bin < 2 || bin >= kTinyBins - 3) continue;
      double theta = std::atan2(right, ahead);
      if (theta < 0) theta += 2 * M_PI;
      const int row = static_cast<int>(std::lround(theta / (2 * M_PI) * kTinyAzimuths)) % kTinyAzimuths;
      for (int da = -2; da <= 2; ++da) {
        const int aa = (row + da + kTinyAzimuths) % kTinyAzimuths;
        for (int db = -8; db <= 8; ++db) scan.row(aa)[bin + db / 3] = static_cast<uint8_t>(r.strength);
      }
    }
    const std::string path = absl::StrCat(dir, "/radar/", ts, ".png");
    if (absl::Status s = radar::WriteOxfordScan(path, scan); !s.ok()) return s;
    index << ts << " 1\n";
    ins << ts << ",INS_SOLUTION_GOOD,0,0,0," << absl::StrCat(p.x) << ',' << absl::StrCat(p.y)
        << ",0,30U,0,0,0,0,0," << absl::StrCat(p.yaw) << "\n";
  }
  if (!index || !ins) return absl::DataLossError(absl::StrCat(dir, ": write failed"));
  return absl::OkStatus();
}

}  // namespace radarplace::client::testing
