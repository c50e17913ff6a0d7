#include "lib/radar/query_views.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "lib/radar/quarter_turn.h"
#include "tests/radar/scene_images.h"

namespace radarplace::radar {
namespace {

TEST(QueryViewsTest, HeadingMajorWithRightThenLeftPerHeading) {
  const std::vector<QueryView> plain = QueryViews({2, 0.0}, 1.0);
  ASSERT_EQ(plain.size(), 2u);
  EXPECT_EQ(plain[1].quarter_turns, 2);
  EXPECT_EQ(plain[1].lateral_offset_px, 0);

  // 3.5 m at 0.5 m/px is 7 pixels; at 1 m/px it rounds to 4 pixels, i.e. 4 m as rendered.
  const std::vector<QueryView> fine = QueryViews({2, 3.5}, 0.5);
  ASSERT_EQ(fine.size(), 6u);
  const int turns[] = {0, 0, 0, 2, 2, 2}, px[] = {0, 7, -7, 0, 7, -7};
  for (int v = 0; v < 6; ++v) {
    EXPECT_EQ(fine[v].quarter_turns, turns[v]) << v;
    EXPECT_EQ(fine[v].lateral_offset_px, px[v]) << v;
    EXPECT_DOUBLE_EQ(fine[v].lateral_offset_m, px[v] * 0.5) << v;
  }
  const std::vector<QueryView> coarse = QueryViews({1, 3.5}, 1.0);
  ASSERT_EQ(coarse.size(), 3u);
  EXPECT_EQ(coarse[1].lateral_offset_px, 4);
  EXPECT_DOUBLE_EQ(coarse[2].lateral_offset_m, -4.0);
}

TEST(QueryViewsTest, ValidationNamesTheFieldAndTheBounds) {
  EXPECT_TRUE(ValidateQuerySearch({4, 0.0}, 128, 1.0).ok());
  EXPECT_TRUE(ValidateQuerySearch({2, 3.5}, 128, 1.0).ok());
  auto bad_headings = ValidateQuerySearch({3, 0.0}, 128, 1.0);
  EXPECT_NE(bad_headings.message().find("headings: expected 1, 2 or 4, got 3"), std::string::npos)
      << bad_headings;
  auto negative = ValidateQuerySearch({1, -1.0}, 128, 1.0);
  EXPECT_NE(negative.message().find("lateral_m: expected 0 or a positive"), std::string::npos)
      << negative;
  EXPECT_FALSE(ValidateQuerySearch({1, NAN}, 128, 1.0).ok());
  auto tiny = ValidateQuerySearch({1, 0.2}, 128, 1.0, "lateral_search_m");  // 0 pixels
  EXPECT_NE(tiny.message().find("lateral_search_m: expected 0 or 1..63 pixels"), std::string::npos)
      << tiny;
  EXPECT_NE(tiny.message().find("got 0.2 m (0 pixels)"), std::string::npos) << tiny;
  EXPECT_TRUE(ValidateQuerySearch({1, 63.0}, 128, 1.0).ok());
  EXPECT_FALSE(ValidateQuerySearch({1, 64.0}, 128, 1.0).ok());  // beyond half the image
}

// The right-hand view of a scan is the scene as a sensor that far to the right sees it,
// at both headings: checked on a scene of point reflectors laid out as the Cartesian
// conversion lays out a scan (row 0 ahead, last column right).
TEST(QueryViewsTest, TheRightViewIsTheSceneFromASensorToTheRight) {
  const int w = 96, d = 4;
  const double mpp = 1.0;
  const auto scene = testing_util::RandomScene(150, 140.0, 7);
  const std::vector<float> here = testing_util::RenderScene(scene, 0, 0, 0, w, mpp);
  const std::vector<QueryView> views = QueryViews({2, d * mpp}, mpp);
  std::vector<float> out(views.size() * w * w);
  RenderQueryViews(here.data(), w, views, out.data());
  const auto view = [&](int v) { return out.data() + static_cast<size_t>(v) * w * w; };

  // What the views should equal: sensors d metres to the right / left of the scan's,
  // facing the same way (yaw 0: right is +y) and turned round (yaw π: right is −y).
  struct Expect { int view; double x, y, yaw; };
  const Expect expected[] = {{1, 0, d, 0}, {2, 0, -d, 0}, {4, 0, -d, M_PI}, {5, 0, d, M_PI}};
  for (const Expect& e : expected) {
    const std::vector<float> truth = testing_util::RenderScene(scene, e.x, e.y, e.yaw, w, mpp);
    // Away from what the shift uncovers. (The turned renders differ from the turned image
    // in blob tails below 0.005: the renderer's blob window is cut at a rounded pixel.)
    double energy = 0, worst = 0;
    for (int r = 8; r < w - 8; ++r) {
      for (int c = 8; c < w - 8; ++c) {
        worst = std::max<double>(worst, std::abs(view(e.view)[r * w + c] - truth[r * w + c]));
        energy += truth[r * w + c];
      }
    }
    EXPECT_LT(worst, 0.005) << "view " << e.view;
    EXPECT_GT(energy, 10.0);  // the check compared a scene, not blank images
    // and the opposite side does not match
    const std::vector<float> other = testing_util::RenderScene(scene, e.x, -e.y, e.yaw, w, mpp);
    double diff = 0;
    for (size_t p = 0; p < other.size(); ++p) diff += std::abs(view(e.view)[p] - other[p]);
    EXPECT_GT(diff, 5.0) << e.view;
  }
  // View 0 is the image itself, view 3 the image turned round.
  for (int p = 0; p < w * w; ++p) ASSERT_EQ(view(0)[p], here[p]);
  std::vector<float> turned(w * w);
  TurnQuarters(here.data(), w, 2, turned.data());
  for (int p = 0; p < w * w; ++p) ASSERT_EQ(view(3)[p], turned[p]);
}

TEST(QueryViewsTest, RendersInPlaceFromTheFirstImage) {
  const int w = 32;
  const auto scene = testing_util::RandomScene(40, 40.0, 3);
  const std::vector<float> here = testing_util::RenderScene(scene, 0, 0, 0, w, 1.0);
  const std::vector<QueryView> views = QueryViews({4, 3.0}, 1.0);
  std::vector<float> separate(views.size() * w * w), in_place(views.size() * w * w);
  RenderQueryViews(here.data(), w, views, separate.data());
  std::copy(here.begin(), here.end(), in_place.begin());
  RenderQueryViews(in_place.data(), w, views, in_place.data());
  EXPECT_EQ(separate, in_place);
}

}  // namespace
}  // namespace radarplace::radar
