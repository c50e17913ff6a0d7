// Radar odometry between two Cartesian scans: the translation and yaw change of a
// sensor moving through a scene of reflectors are recovered, with the project's signs
// (forward = ahead, right = +y, yaw > 0 turning right); scans that share nothing give
// no estimate.
#include "lib/radar/scan_odometry.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "tests/radar/scene_images.h"

namespace radarplace::radar {
namespace {

using testing_util::RandomScene;
using testing_util::RenderScene;

constexpr int kWidth = 128;
constexpr double kMpp = 1.0;

struct Move {
  double forward, right, yaw;
};

class ScanOdometryMoves : public ::testing::TestWithParam<Move> {};

TEST_P(ScanOdometryMoves, RecoversTheMotion) {
  const Move m = GetParam();
  const auto scene = RandomScene(400, 300, 7);
  const double x0 = 3, y0 = -2, yaw0 = 0.3;
  const auto before = RenderScene(scene, x0, y0, yaw0, kWidth, kMpp);
  // The move is in the sensor's frame at the first scan.
  const double x1 = x0 + std::cos(yaw0) * m.forward - std::sin(yaw0) * m.right;
  const double y1 = y0 + std::sin(yaw0) * m.forward + std::cos(yaw0) * m.right;
  const auto after = RenderScene(scene, x1, y1, yaw0 + m.yaw, kWidth, kMpp);
  const auto motion = ScanOdometry(kWidth, kMpp).Estimate(before.data(), after.data());
  ASSERT_TRUE(motion.has_value());
  EXPECT_NEAR(motion->distance_m, std::hypot(m.forward, m.right), 0.25);
  EXPECT_NEAR(motion->forward_m, m.forward, 0.35);
  EXPECT_NEAR(motion->right_m, m.right, 0.35);
  EXPECT_NEAR(motion->yaw_change_rad, m.yaw, 0.01);
  EXPECT_GT(motion->response, 0.2);
}

INSTANTIATE_TEST_SUITE_P(Moves, ScanOdometryMoves,
                         ::testing::Values(Move{0, 0, 0}, Move{1.9, 0, 0}, Move{3.5, 0.4, 0},
                                           Move{-1.2, 0, 0}, Move{1.5, 0, 0.09},
                                           Move{1.0, 0.2, -0.17}));

TEST(ScanOdometry, ScansThatShareNothingGiveNoEstimate) {
  const auto a = RenderScene(RandomScene(400, 300, 1), 0, 0, 0, kWidth, kMpp);
  const auto b = RenderScene(RandomScene(400, 300, 2), 0, 0, 0, kWidth, kMpp);
  const ScanOdometry odometry(kWidth, kMpp);
  EXPECT_FALSE(odometry.Estimate(a.data(), b.data()).has_value());
  const std::vector<float> empty(kWidth * kWidth, 0.0f);
  EXPECT_FALSE(odometry.Estimate(empty.data(), empty.data()).has_value());
  EXPECT_FALSE(odometry.Estimate(a.data(), empty.data()).has_value());
}

TEST(ScanOdometry, ShiftsBeyondTheLimitAreRefused) {
  const auto scene = RandomScene(400, 300, 3);
  const auto a = RenderScene(scene, 0, 0, 0, kWidth, kMpp);
  const auto b = RenderScene(scene, 40, 0, 0, kWidth, kMpp);  // 40 px of 128: over 25 %
  EXPECT_FALSE(ScanOdometry(kWidth, kMpp).Estimate(a.data(), b.data()).has_value());
}

}  // namespace
}  // namespace radarplace::radar
