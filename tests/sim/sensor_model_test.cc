// The sensor model on hand-built worlds: occlusion, point-target geometry,
// speckle statistics and motion during the sweep.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>

#include "lib/sim/radar_model.h"
#include "lib/sim/random.h"

namespace radarplace::sim {
namespace {

constexpr double kRes = radar::kOxfordRangeResolutionM;

// Sensor standing still at `p` facing `yaw`.
std::vector<DrivePose> Standing(const Vec2& p, double yaw, int azimuths = 400) {
  std::vector<DrivePose> poses(azimuths);
  for (int a = 0; a < azimuths; ++a) poses[a] = {a * 625, p, yaw, 0.0};
  return poses;
}

int Bin(double metres) { return static_cast<int>(metres / kRes); }

double MeanPower(const radar::PolarScan& scan, int a0, int a1, int b0, int b1) {
  double sum = 0;
  int n = 0;
  for (int a = a0; a <= a1; ++a) {
    for (int b = b0; b <= b1; ++b) {
      sum += scan.at((a + scan.num_azimuths()) % scan.num_azimuths(), b);
      ++n;
    }
  }
  return sum / n;
}

TEST(SensorModelTest, WallOccludesWhatLiesBehindIt) {
  City city = City::Empty(120, 0.25, Material::kAsphalt);
  // Far wall 35 m ahead of the sensor at (20, 60); heading north (yaw 0 = azimuth 0 ahead).
  city.mutable_grid().DrawSolid({{55, 50}, {56, 50}, {56, 70}, {55, 70}}, Material::kBuilding, Material::kBuildingCorner);
  const RadarModel model{RadarConfig{}};
  RadarModel::Buffers buffers;
  const Scene scene;
  const auto open = model.RenderFromPoses(city, scene, Standing({20, 60}, 0.0), 0, 7, &buffers);
  // The far wall is visible ahead at 35 m…
  const double far_open = MeanPower(open, -2, 2, Bin(35) - 3, Bin(35) + 8);
  // …until a near wall 15 m ahead hides it.
  city.mutable_grid().DrawSolid({{35, 52}, {36, 52}, {36, 68}, {35, 68}}, Material::kBuilding, Material::kBuildingCorner);
  const auto hidden = model.RenderFromPoses(city, scene, Standing({20, 60}, 0.0), 0, 7, &buffers);
  const double near_wall = MeanPower(hidden, -2, 2, Bin(15) - 3, Bin(15) + 8);
  const double far_hidden = MeanPower(hidden, -2, 2, Bin(35) - 3, Bin(35) + 8);
  const double noise = MeanPower(hidden, -2, 2, Bin(45), Bin(55));
  EXPECT_GT(far_open, noise + 60) << "far wall must stand out when nothing is in front";
  EXPECT_GT(near_wall, noise + 60);
  EXPECT_LT(far_hidden, noise + 12) << "behind the near wall only the noise floor remains";
  // Away from the walls (azimuth 100 = 90° right) the two scans see the same empty road.
  EXPECT_NEAR(MeanPower(open, 95, 105, Bin(20), Bin(40)), MeanPower(hidden, 95, 105, Bin(20), Bin(40)), 3.0);
}

TEST(SensorModelTest, VegetationIsPartlyTransparent) {
  City city = City::Empty(120, 0.25, Material::kAsphalt);
  city.mutable_grid().DrawSolid({{55, 50}, {56, 50}, {56, 70}, {55, 70}}, Material::kBuilding, Material::kBuildingCorner);
  city.mutable_grid().FillPolygon({{35, 52}, {37, 52}, {37, 68}, {35, 68}}, Material::kHedge);
  RadarConfig config;
  config.speckle = false;
  const RadarModel model{config};
  RadarModel::Buffers buffers;
  const auto scan = model.RenderFromPoses(city, Scene{}, Standing({20, 60}, 0.0), 0, 7, &buffers);
  const double behind = MeanPower(scan, -2, 2, Bin(35) - 3, Bin(35) + 8);
  const double noise = MeanPower(scan, -2, 2, Bin(45), Bin(55));
  EXPECT_GT(behind, noise + 20) << "the wall must still show through a hedge";
  // A dense summer hedge hides more than a thin winter one.
  Scene summer, winter;
  summer.foliage = 1.3;
  winter.foliage = 0.4;
  const auto s = model.RenderFromPoses(city, summer, Standing({20, 60}, 0.0), 0, 7, &buffers);
  const auto w = model.RenderFromPoses(city, winter, Standing({20, 60}, 0.0), 0, 7, &buffers);
  EXPECT_GT(MeanPower(w, -2, 2, Bin(35) - 3, Bin(35) + 8), MeanPower(s, -2, 2, Bin(35) - 3, Bin(35) + 8) + 4);
}

TEST(SensorModelTest, PoleAppearsAtItsRangeBinAndAzimuth) {
  City city = City::Empty(120, 0.25, Material::kAsphalt);
  const Vec2 sensor{60, 60};
  const double yaw = 0.3;  // the vehicle heads a little east of north
  // A pole 30 m away at 45° clockwise from the vehicle's heading → azimuth 50.
  city.AddPoint({sensor + Direction(yaw + kPi / 4) * 30.0, 3.0});
  city.BuildIndex();
  const RadarModel model{RadarConfig{}};
  RadarModel::Buffers buffers;
  const auto scan = model.RenderFromPoses(city, Scene{}, Standing(sensor, yaw), 0, 3, &buffers);
  int best_a = -1, best_b = -1, best = -1;
  for (int a = 0; a < 400; ++a) {
    for (int b = Bin(5); b < scan.num_bins; ++b) {
      if (scan.at(a, b) > best) {
        best = scan.at(a, b);
        best_a = a;
        best_b = b;
      }
    }
  }
  EXPECT_NEAR(best_a, 50, 1);
  EXPECT_NEAR(best_b, Bin(30), 3);
  EXPECT_GT(best, 150);
  // The 1.8° beam spreads it over neighbouring azimuths, weaker further off boresight.
  auto peak_near = [&](int a) {
    int m = 0;
    for (int b = Bin(30) - 4; b <= Bin(30) + 4; ++b) m = std::max<int>(m, scan.at(a, b));
    return m;
  };
  EXPECT_GT(peak_near(51), peak_near(60) + 20);
  EXPECT_GT(peak_near(49), peak_near(40) + 20);
}

TEST(SensorModelTest, SpeckleHasTheExponentialSpread) {
  // Uniform grass: identical scene, two seeds. Speckle is the only difference, and
  // 20·log10 of a unit exponential has standard deviation 11.14 counts (5.57 dB),
  // so the difference of two independent draws has 11.14·√2 = 15.76.
  City city = City::Empty(60, 0.25, Material::kGrass);
  RadarConfig config;
  config.noise = false;
  config.artefacts = false;
  const RadarModel model{config};
  RadarModel::Buffers buffers;
  const auto a = model.RenderFromPoses(city, Scene{}, Standing({30, 30}, 0.0), 0, 11, &buffers);
  const auto b = model.RenderFromPoses(city, Scene{}, Standing({30, 30}, 0.0), 0, 12, &buffers);
  RadarConfig clean = config;
  clean.speckle = false;
  const RadarModel clean_model{clean};
  const auto c = clean_model.RenderFromPoses(city, Scene{}, Standing({30, 30}, 0.0), 0, 11, &buffers);
  double sum = 0, sum2 = 0, offset = 0;
  int n = 0;
  for (int az = 0; az < 400; ++az) {
    for (int bin = Bin(8); bin < Bin(20); ++bin) {
      const double va = a.at(az, bin), vb = b.at(az, bin), vc = c.at(az, bin);
      if (va <= 0 || vb <= 0 || va >= 255 || vb >= 255 || vc < 60) continue;  // unclipped only
      sum += va - vb;
      sum2 += (va - vb) * (va - vb);
      offset += va - vc;
      ++n;
    }
  }
  ASSERT_GT(n, 50000);
  const double mean = sum / n;
  const double sd = std::sqrt(sum2 / n - mean * mean);
  EXPECT_NEAR(mean, 0.0, 0.3);
  EXPECT_NEAR(sd, 15.76, 0.6);
  // Speckle's mean in dB is −2.51 dB = −5.0 counts.
  EXPECT_NEAR(offset / n, -5.0, 0.4);
  // Correlated over neighbouring bins (resolution coarser than a bin), not beyond.
  auto lag_correlation = [&](int lag) {
    double sxy = 0, sxx = 0;
    int m = 0;
    for (int az = 0; az < 400; ++az) {
      for (int bin = Bin(8); bin < Bin(20); ++bin) {
        const double x = a.at(az, bin) - b.at(az, bin) - mean;
        const double y = a.at(az, bin + lag) - b.at(az, bin + lag) - mean;
        sxy += x * y;
        sxx += x * x;
        ++m;
      }
    }
    return sxy / sxx;
  };
  EXPECT_GT(lag_correlation(1), 0.2);
  EXPECT_LT(lag_correlation(1), 0.7);
  EXPECT_LT(std::abs(lag_correlation(3)), 0.1);
}

TEST(SensorModelTest, MotionDuringTheSweepShiftsLaterAzimuths) {
  // Two identical poles 30 m ahead and 30 m behind the sweep's starting position.
  // Driving north at 10 m/s, azimuth 0 (ahead) is captured first and azimuth 200
  // (behind) half a sweep later, 1.25 m further on: the rear pole reads 1.25 m further.
  City city = City::Empty(200, 0.25, Material::kAsphalt);
  const Vec2 start{100, 100};
  city.AddPoint({start + Vec2{30, 0}, 3.0});
  city.AddPoint({start + Vec2{-30, 0}, 3.0});
  city.BuildIndex();
  DriveSpec spec;
  for (int i = 0; i <= 60; ++i) {
    spec.path.push_back({70.0 + i, 100.0});
    spec.speed_limit.push_back(10.0);
  }
  spec.accel = 100;
  spec.decel = 100;
  const Drive drive = Drive::Build(spec);
  RadarConfig config;
  config.doppler_beta_s = 0;  // motion distortion alone; Doppler has its own test
  const RadarModel model{config};
  // Find the sweep start time at which the vehicle is at `start`.
  int64_t t = 0;
  while (drive.PoseAt(t).position.x < start.x) t += 100;
  RadarModel::Buffers buffers;
  const auto scan = model.Render(city, Scene{}, drive, t, 5, &buffers);
  const DrivePose first = drive.PoseAt(scan.azimuth_timestamps_us.front());
  const DrivePose last = drive.PoseAt(scan.azimuth_timestamps_us.back());
  EXPECT_NEAR(static_cast<double>(scan.azimuth_timestamps_us.back() - scan.azimuth_timestamps_us.front()), 249375.0, 2.0);
  EXPECT_GT((last.position - first.position).Norm(), 2.0) << "first and last azimuth from different poses";
  auto peak_bin = [&](int a) {
    int best = 0, at = 0;
    for (int b = Bin(20); b < Bin(40); ++b) {
      if (scan.at(a, b) > best) {
        best = scan.at(a, b);
        at = b;
      }
    }
    return at;
  };
  const double ahead_m = (peak_bin(0) + 0.5) * kRes, behind_m = (peak_bin(200) + 0.5) * kRes;
  EXPECT_NEAR(ahead_m, 30.0, 0.25);
  EXPECT_NEAR(behind_m - ahead_m, 1.25, 0.25);
}

TEST(SensorModelTest, DopplerShiftsTargetsAheadNearerAndBehindFurther) {
  City city = City::Empty(200, 0.25, Material::kAsphalt);
  const Vec2 sensor{100, 100};
  city.AddPoint({sensor + Vec2{30, 0}, 3.0});
  city.AddPoint({sensor + Vec2{-30, 0}, 3.0});
  city.BuildIndex();
  std::vector<DrivePose> poses = Standing(sensor, 0.0);
  for (auto& p : poses) p.speed = 10.0;  // same position (no motion distortion), but moving
  const RadarModel model{RadarConfig{}};
  RadarModel::Buffers buffers;
  const auto scan = model.RenderFromPoses(city, Scene{}, poses, 0, 5, &buffers);
  auto peak_m = [&](int a) {
    int best = 0, at = 0;
    for (int b = Bin(20); b < Bin(40); ++b) {
      if (scan.at(a, b) > best) {
        best = scan.at(a, b);
        at = b;
      }
    }
    return (at + 0.5) * kRes;
  };
  const double shift = RadarConfig{}.doppler_beta_s * 10.0;
  EXPECT_NEAR(peak_m(0), 30.0 - shift, 0.15);
  EXPECT_NEAR(peak_m(200), 30.0 + shift, 0.15);
}

TEST(SensorModelTest, SameSeedSameScanDifferentSeedDifferentSpeckle) {
  City city = City::Empty(80, 0.25, Material::kGrass);
  city.mutable_grid().DrawSolid({{50, 30}, {55, 30}, {55, 50}, {50, 50}}, Material::kBuilding, Material::kBuildingCorner);
  const RadarModel model{RadarConfig{}};
  RadarModel::Buffers b1, b2;
  const auto x = model.RenderFromPoses(city, Scene{}, Standing({40, 40}, 0.0), 0, 99, &b1);
  const auto y = model.RenderFromPoses(city, Scene{}, Standing({40, 40}, 0.0), 0, 99, &b2);
  const auto z = model.RenderFromPoses(city, Scene{}, Standing({40, 40}, 0.0), 0, 100, &b2);
  EXPECT_EQ(x.power, y.power);
  EXPECT_NE(x.power, z.power);
  EXPECT_TRUE(x.Validate().ok());
}

}  // namespace
}  // namespace radarplace::sim
