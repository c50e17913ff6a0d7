// Look-alike search on hand-made embeddings and poses.
#include "lib/train/look_alikes.h"

#include <cmath>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace radarplace::train {
namespace {

using testing::ElementsAre;

// Unit vectors at angle θ in the plane of the first two of 9 dimensions (9: the dot
// product's tail past its blocks of eight is covered too).
std::vector<float> Angles(const std::vector<double>& degrees) {
  std::vector<float> out;
  for (double d : degrees) {
    std::vector<float> v(9, 0.0f);
    v[0] = static_cast<float>(std::cos(d * M_PI / 180));
    v[8] = static_cast<float>(std::sin(d * M_PI / 180));
    out.insert(out.end(), v.begin(), v.end());
  }
  return out;
}

TEST(LookAlikesTest, MostAlikeFarScansOfTheSameAreaFirst) {
  // Six scans along x at 0, 50, 150, 300, 310 and 0 m (the last in another area).
  // Embedding angles 0, 5, 22, 10, 40 and 0 degrees.
  const auto e = Angles({0, 5, 22, 10, 40, 0});
  const std::vector<radar::Pose2D> poses = {{0, 0, 0},   {50, 0, 0},  {150, 0, 0},
                                            {300, 0, 0}, {310, 0, 0}, {0, 0, 0}};
  const std::vector<int> area = {0, 0, 0, 0, 0, 1};
  auto lists = FindLookAlikes(e, 9, poses, area, 100, 2, 2);
  ASSERT_TRUE(lists.ok()) << lists.status();
  // Scan 0: scan 1 is the most alike but only 50 m away; of 2 (22°), 3 (10°), 4 (40°)
  // the two nearest in angle are 3 then 2. Scan 5 is another city.
  EXPECT_THAT((*lists)[0], ElementsAre(3, 2));
  // Scan 1 (5°): scan 2 lies exactly 100 m away, allowed; 3 (5° off) beats 2 (17° off).
  EXPECT_THAT((*lists)[1], ElementsAre(3, 2));
  // Scan 3 (10°): 4 is only 10 m away; 1 (5° off), 0 (10° off), 2 (12° off) → 1, 0.
  EXPECT_THAT((*lists)[3], ElementsAre(1, 0));
  EXPECT_TRUE((*lists)[5].empty());
  // Every scan is kept when per_scan exceeds what there is.
  auto all = FindLookAlikes(e, 9, poses, area, 100, 10, 1);
  ASSERT_TRUE(all.ok());
  EXPECT_THAT((*all)[0], ElementsAre(3, 2, 4));
  // Scan 2 (22°): 3 is 12° off, 1 17°, 4 18°, 0 22°.
  EXPECT_THAT((*all)[2], ElementsAre(3, 1, 4, 0));
}

TEST(LookAlikesTest, SizesAndOptionsAreChecked) {
  const auto e = Angles({0, 5});
  const std::vector<radar::Pose2D> poses(2);
  EXPECT_THAT(std::string(FindLookAlikes(e, 9, poses, {0}, 100, 2, 1).status().message()),
              testing::HasSubstr("expected 2 areas and 2 × 9 embedding values, got 1 and 18"));
  EXPECT_FALSE(FindLookAlikes(e, 8, poses, {0, 0}, 100, 2, 1).ok());
  EXPECT_TRUE(ValidateLookAlikeOptions({}).ok());
  EXPECT_THAT(std::string(ValidateLookAlikeOptions({1.0, 100, 8}).message()),
              testing::HasSubstr("look-alike share"));
  EXPECT_THAT(std::string(ValidateLookAlikeOptions({0.5, 0, 8}).message()),
              testing::HasSubstr("look-alike separation"));
  EXPECT_THAT(std::string(ValidateLookAlikeOptions({0.5, 100, 0}).message()),
              testing::HasSubstr("look-alikes per scan"));
}

}  // namespace
}  // namespace radarplace::train
