// Condition augmentation: each change is what its header says, bounded, and a function
// of the seed.
#include "lib/train/condition_augment.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

namespace radarplace::train {
namespace {

constexpr int kW = 64;

// A radar-like image: a noise floor of 36 counts with a few strong returns.
std::vector<float> RadarLikeImage() {
  std::vector<float> image(kW * kW, 36.f / 255.f);
  for (int r = 10; r < 14; ++r) {
    for (int c = 5; c < 60; ++c) image[r * kW + c] = 180.f / 255.f;
  }
  for (int r = 30; r < 50; ++r) image[r * kW + 40] = (100.f + r) / 255.f;
  return image;
}

TEST(ConditionAugmentTest, DisabledOptionsLeaveTheImageAlone) {
  auto image = RadarLikeImage();
  const auto original = image;
  AugmentConditions(image.data(), kW, 1.0, ConditionAugmentOptions{}, 5);
  EXPECT_EQ(image, original);
  EXPECT_FALSE(ConditionAugmentOptions{}.enabled());
  EXPECT_TRUE(ConditionAugmentOptions::Standard().enabled());
}

TEST(ConditionAugmentTest, TheSameSeedGivesTheSameImageAndAnotherSeedAnother) {
  const auto options = ConditionAugmentOptions::Standard();
  auto a = RadarLikeImage(), b = RadarLikeImage(), c = RadarLikeImage();
  AugmentConditions(a.data(), kW, 1.0, options, 11);
  AugmentConditions(b.data(), kW, 1.0, options, 11);
  AugmentConditions(c.data(), kW, 1.0, options, 12);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
}

TEST(ConditionAugmentTest, GainMovesEveryPixelByOneBoundedOffset) {
  ConditionAugmentOptions options;
  options.gain_db = 3;
  double largest = 0;
  for (uint64_t seed = 0; seed < 50; ++seed) {
    const auto original = RadarLikeImage();
    auto image = original;
    AugmentConditions(image.data(), kW, 1.0, options, seed);
    const float offset = image[0] - original[0];
    for (int i = 0; i < kW * kW; ++i) ASSERT_NEAR(image[i] - original[i], offset, 1e-6) << i;
    // 2 counts per dB on the 8-bit scale.
    ASSERT_LE(std::abs(offset), 3 * 2 / 255.0 + 1e-6);
    largest = std::max(largest, std::abs(static_cast<double>(offset)));
  }
  EXPECT_GT(largest, 2 * 2 / 255.0);  // the range is used, not just its middle
}

TEST(ConditionAugmentTest, ContrastScalesReturnsAboutTheNoiseFloor) {
  ConditionAugmentOptions options;
  options.contrast = 0.25;
  const auto original = RadarLikeImage();
  const float floor = 36.f / 255.f;
  bool changed = false;
  for (uint64_t seed = 0; seed < 20; ++seed) {
    auto image = original;
    AugmentConditions(image.data(), kW, 1.0, options, seed);
    const float k = (image[10 * kW + 5] - floor) / (original[10 * kW + 5] - floor);
    ASSERT_GE(k, 0.75f - 1e-5f);
    ASSERT_LE(k, 1.25f + 1e-5f);
    for (int i = 0; i < kW * kW; ++i) {
      if (original[i] <= floor) {
        ASSERT_EQ(image[i], original[i]) << "the noise floor itself moved at " << i;
      } else {
        ASSERT_NEAR(image[i] - floor, k * (original[i] - floor), 1e-5) << i;
      }
    }
    changed |= std::abs(k - 1) > 0.05f;
  }
  EXPECT_TRUE(changed);
}

TEST(ConditionAugmentTest, OccludersAreBoxesAtTheNoiseFloorWithinTheirSizes) {
  ConditionAugmentOptions options;
  options.occluders = 3;
  options.occluder_min_m = 4;
  options.occluder_max_m = 8;
  // The noise floor in 40 of 64 rows (so it is the median), returns in the rest, so that
  // a box changes pixels wherever it overlaps them.
  std::vector<float> original(kW * kW, 36.f / 255.f);
  std::fill(original.begin() + 40 * kW, original.end(), 150.f / 255.f);
  int with_boxes = 0;
  for (uint64_t seed = 0; seed < 40; ++seed) {
    auto image = original;
    AugmentConditions(image.data(), kW, 2.0, options, seed);  // 2 m/px: sides 2-4 px
    int changed = 0;
    for (int i = 0; i < kW * kW; ++i) {
      if (image[i] != original[i]) {
        ++changed;
        ASSERT_EQ(image[i], 36.f / 255.f) << "an occluder is not at the noise floor";
      }
    }
    ASSERT_LE(changed, 3 * 4 * 4);
    with_boxes += changed > 0;
  }
  EXPECT_GT(with_boxes, 10);
}

TEST(ConditionAugmentTest, ValidateNamesTheField) {
  ConditionAugmentOptions o;
  o.contrast = 1.0;
  EXPECT_NE(o.Validate().message().find("contrast"), std::string::npos);
  o = {};
  o.gain_db = -1;
  EXPECT_NE(o.Validate().message().find("gain_db"), std::string::npos);
  o = {};
  o.occluder_min_m = 5;
  o.occluder_max_m = 2;
  EXPECT_NE(o.Validate().message().find("occluder sizes"), std::string::npos);
  EXPECT_TRUE(ConditionAugmentOptions::Standard().Validate().ok());
}

}  // namespace
}  // namespace radarplace::train
