#include "lib/radar/quarter_turn.h"

#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "lib/radar/azimuth_roll.h"
#include "lib/radar/cartesian.h"

namespace radarplace::radar {
namespace {

TEST(QuarterTurnTest, TurnsClockwiseAndFourTurnsAreTheIdentity) {
  // 2×2: [a b; c d] turned clockwise is [c a; d b].
  const float in[4] = {1, 2, 3, 4};
  float out[4];
  TurnQuarters(in, 2, 1, out);
  EXPECT_EQ(std::vector<float>(out, out + 4), (std::vector<float>{3, 1, 4, 2}));
  TurnQuarters(in, 2, 2, out);
  EXPECT_EQ(std::vector<float>(out, out + 4), (std::vector<float>{4, 3, 2, 1}));
  TurnQuarters(in, 2, -1, out);  // = 3 quarters
  EXPECT_EQ(std::vector<float>(out, out + 4), (std::vector<float>{2, 4, 1, 3}));
  TurnQuarters(in, 2, 4, out);
  EXPECT_EQ(std::vector<float>(out, out + 4), (std::vector<float>{1, 2, 3, 4}));
}

// A half turn of the Cartesian image is the image of the scan rolled by half its
// azimuths: heading search on images equals turning the scan in polar.
TEST(QuarterTurnTest, HalfTurnEqualsRollingTheScanByHalfItsAzimuths) {
  std::mt19937 rng(3);
  PolarScan scan = MakeEmptyScan(400, 200, 0.5);
  for (auto& p : scan.power) p = static_cast<uint8_t>(rng());
  PolarToCartesian p2c(CartesianGeometry{64, 1.0}, 400, 200, 0.5);
  const std::vector<float> plain = p2c.Convert(scan);
  const std::vector<float> rolled = p2c.Convert(RollAzimuths(scan, 200));
  std::vector<float> turned(plain.size());
  TurnQuarters(plain.data(), 64, 2, turned.data());
  int differing = 0;
  for (size_t i = 0; i < plain.size(); ++i) {
    // Equal up to the conversion's 1/32-pixel rounding of the sample angle.
    EXPECT_NEAR(turned[i], rolled[i], 1.0 / 32 + 1e-4) << i;
    differing += std::abs(turned[i] - rolled[i]) > 1e-6;
  }
  EXPECT_LT(differing, 64 * 64 / 10);
}

}  // namespace
}  // namespace radarplace::radar
