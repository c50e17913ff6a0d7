#include "tests/train/tiny_foray.h"

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <random>

#include <gtest/gtest.h>

#include "lib/radar/oxford_png.h"
#include "lib/radar/polar_scan.h"

namespace radarplace::train::testing_util {

std::vector<double> EvenTimes(int n, double period_s) {
  std::vector<double> t;
  for (int i = 0; i < n; ++i) t.push_back(i * period_s);
  return t;
}

void WriteTinyForay(const std::string& dir, const std::vector<double>& timestamps_s, int azimuths,
                    int bins, unsigned seed) {
  std::filesystem::create_directories(dir + "/radar");
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> along(-30, 230), across(-20, 20);
  std::vector<std::pair<double, double>> reflectors;
  for (int i = 0; i < 120; ++i) reflectors.emplace_back(along(rng), across(rng));
  std::ofstream index(dir + "/radar.timestamps");
  const double res = radarplace::radar::kOxfordRangeResolutionM;
  for (double t : timestamps_s) {
    const int64_t ts = 1500000000000000 + static_cast<int64_t>(std::llround(t * 1e6));
    auto scan = radarplace::radar::MakeEmptyScan(azimuths, bins, res, ts);
    for (int a = 0; a < azimuths; ++a) scan.azimuth_timestamps_us[a] = ts;
    const double x0 = 4.0 * t;
    for (const auto& [rx, ry] : reflectors) {
      const double dx = rx - x0, dy = ry;
      const double r = std::hypot(dx, dy);
      const int b = static_cast<int>(r / res);
      if (b < 2 || b >= bins - 2) continue;
      double theta = std::atan2(dy, dx);
      if (theta < 0) theta += 2 * M_PI;
      const int a = static_cast<int>(std::lround(theta / (2 * M_PI) * azimuths)) % azimuths;
      for (int db = -2; db <= 2; ++db) scan.row(a)[b + db] = 255;
    }
    ASSERT_TRUE(radarplace::radar::WriteOxfordScan(dir + "/radar/" + std::to_string(ts) + ".png", scan).ok());
    index << ts << " 0\n";
  }
}

}  // namespace radarplace::train::testing_util
