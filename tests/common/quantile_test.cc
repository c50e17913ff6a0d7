// The two quantile conventions, on hand-checked samples.
#include "lib/common/quantile.h"

#include <gtest/gtest.h>

namespace radarplace {
namespace {

TEST(QuantileTest, NearestRankPicksASample) {
  const std::vector<double> sorted = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10};
  EXPECT_DOUBLE_EQ(NearestRankQuantile(sorted, 0.5), 5);   // 5 of 10 at or below
  EXPECT_DOUBLE_EQ(NearestRankQuantile(sorted, 0.51), 6);
  EXPECT_DOUBLE_EQ(NearestRankQuantile(sorted, 0.99), 10);
  EXPECT_DOUBLE_EQ(NearestRankQuantile(sorted, 0.0), 1);
  EXPECT_DOUBLE_EQ(NearestRankQuantile({}, 0.5), 0);
  EXPECT_DOUBLE_EQ(NearestRankQuantileOf({10, 1, 7, 3, 5, 9, 2, 8, 4, 6}, 0.9), 9);
}

TEST(QuantileTest, InterpolatedLiesBetweenRanks) {
  EXPECT_DOUBLE_EQ(InterpolatedQuantile({4, 0, 2}, 0.5), 2);
  EXPECT_DOUBLE_EQ(InterpolatedQuantile({0, 10}, 0.25), 2.5);
  EXPECT_DOUBLE_EQ(InterpolatedQuantile({0, 10}, 1.5), 10);  // q clamped
  EXPECT_DOUBLE_EQ(InterpolatedQuantile({}, 0.5), 0);
}

}  // namespace
}  // namespace radarplace
