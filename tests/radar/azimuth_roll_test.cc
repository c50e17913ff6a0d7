#include "lib/radar/azimuth_roll.h"

#include <random>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "lib/radar/cartesian.h"

namespace radarplace::radar {
namespace {

TEST(AzimuthRollTest, RowAComesFromRowAMinusR) {
  PolarScan scan = MakeEmptyScan(5, 2, 1.0, 10);
  for (int a = 0; a < 5; ++a) scan.row(a)[0] = scan.row(a)[1] = static_cast<uint8_t>(a);
  const PolarScan rolled = RollAzimuths(scan, 2);
  for (int a = 0; a < 5; ++a) EXPECT_EQ(rolled.at(a, 0), (a - 2 + 5) % 5) << a;
  EXPECT_EQ(rolled.azimuths_rad, scan.azimuths_rad);  // the sensor frame stays
  EXPECT_EQ(RollAzimuths(scan, -3).power, rolled.power);
  EXPECT_EQ(RollAzimuths(scan, 7).power, rolled.power);
  EXPECT_EQ(RollAzimuths(scan, 5).power, scan.power);
}

// Rolling by +A/4 rows turns the world by +90° in azimuth, from ahead (up) towards the
// right: the Cartesian image rotates 90° clockwise.
TEST(AzimuthRollTest, QuarterRollRotatesCartesianImageClockwise) {
  std::mt19937 rng(11);
  PolarScan scan = MakeEmptyScan(400, 200, 0.5);
  for (auto& p : scan.power) p = static_cast<uint8_t>(rng());
  CartesianGeometry g{64, 1.0};
  PolarToCartesian p2c(g, 400, 200, 0.5);
  const std::vector<float> rolled = p2c.Convert(RollAzimuths(scan, 100));
  std::vector<float> plain = p2c.Convert(scan);
  cv::Mat plain_img(64, 64, CV_32F, plain.data()), rotated;
  cv::rotate(plain_img, rotated, cv::ROTATE_90_CLOCKWISE);
  cv::Mat counter;
  cv::rotate(plain_img, counter, cv::ROTATE_90_COUNTERCLOCKWISE);
  double worst = 0, worst_counter = 0;
  int differing = 0;
  for (int i = 0; i < 64; ++i) {
    for (int j = 0; j < 64; ++j) {
      const double d = std::abs(rolled[i * 64 + j] - rotated.at<float>(i, j));
      worst = std::max(worst, d);
      differing += d > 1e-6;
      worst_counter = std::max<double>(worst_counter,
                                       std::abs(rolled[i * 64 + j] - counter.at<float>(i, j)));
    }
  }
  // Equal up to the 1/32-pixel rounding of the sample angle.
  EXPECT_LT(worst, 1.0 / 32 + 1e-4);
  EXPECT_LT(differing, 64 * 64 / 10);
  EXPECT_GT(worst_counter, 0.3);  // the other direction is clearly wrong
}

TEST(AzimuthRollTest, InPlaceRollMatchesCopy) {
  PolarScan scan = MakeEmptyScan(6, 3, 1.0);
  for (size_t k = 0; k < scan.power.size(); ++k) scan.power[k] = static_cast<uint8_t>(k);
  std::vector<uint8_t> grid = scan.power;
  RollAzimuthRows(grid.data(), 6, 3, 4);
  EXPECT_EQ(grid, RollAzimuths(scan, 4).power);
}

}  // namespace
}  // namespace radarplace::radar
