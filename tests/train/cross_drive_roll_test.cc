// The roll a cross-drive positive gets turns it to its anchor's heading: checked on the
// simulator's sensor model, whose azimuths run with yaw (bearing = yaw + azimuth), as the
// Oxford radar's and INS's do.
#include <cmath>

#include <gtest/gtest.h>

#include "lib/radar/azimuth_roll.h"
#include "lib/sim/radar_model.h"
#include "lib/train/batch_sampler.h"

namespace radarplace::train {
namespace {

std::vector<sim::DrivePose> Standing(const sim::Vec2& p, double yaw) {
  std::vector<sim::DrivePose> poses(400);
  for (int a = 0; a < 400; ++a) poses[a] = {a * 625, p, yaw, 0.0};
  return poses;
}

double RowDifference(const radar::PolarScan& a, const radar::PolarScan& b) {
  double sum = 0;
  for (int r = 0; r < a.num_azimuths(); ++r) {
    for (int k = 0; k < 400; ++k) sum += std::abs(a.at(r, k) - b.at(r, k));
  }
  return sum;
}

TEST(CrossDriveRollTest, TheRollTurnsTheOtherDriveToTheAnchorsHeading) {
  // An L of walls north and east of the sensor: asymmetric, so a wrong turn shows.
  sim::City city = sim::City::Empty(120, 0.25, sim::Material::kAsphalt);
  city.mutable_grid().DrawSolid({{75, 40}, {76, 40}, {76, 80}, {75, 80}}, sim::Material::kBuilding,
                                sim::Material::kBuildingCorner);
  city.mutable_grid().DrawSolid({{50, 85}, {70, 85}, {70, 86}, {50, 86}}, sim::Material::kBuilding,
                                sim::Material::kBuildingCorner);
  sim::RadarConfig config;
  config.speckle = false;
  config.noise = false;
  const sim::RadarModel model{config};
  sim::RadarModel::Buffers buffers;
  const double turn = 30 * M_PI / 180;
  const auto anchor = model.RenderFromPoses(city, {}, Standing({60, 60}, 0.0), 0, 1, &buffers);
  const auto other = model.RenderFromPoses(city, {}, Standing({60, 60}, turn), 0, 1, &buffers);

  std::vector<std::vector<int64_t>> times(2);
  CrossDrivePositives cross;
  cross.radius_m = 2;
  cross.area = {0, 0};
  for (int f = 0; f < 2; ++f) {
    for (int i = 0; i < 12; ++i) times[f].push_back(int64_t{250000} * i);
    cross.poses.push_back(std::vector<radar::Pose2D>(12, {60, 60, f == 0 ? 0.0 : turn}));
  }
  auto sampler = BatchSampler::Create(Strategy::kVT, {2.0, 6.0}, times, 400, 2, 0, false, cross);
  ASSERT_TRUE(sampler.ok()) << sampler.status();
  const int roll = sampler->CrossDriveCandidates(0, 0).front().roll;
  EXPECT_EQ(std::abs(roll), 33);
  const double right = RowDifference(anchor, radar::RollAzimuths(other, roll));
  const double wrong = RowDifference(anchor, radar::RollAzimuths(other, -roll));
  EXPECT_LT(right, 0.3 * wrong) << "the roll turns the view the wrong way";
}

}  // namespace
}  // namespace radarplace::train
