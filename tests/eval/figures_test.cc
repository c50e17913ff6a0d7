#include "lib/eval/figures.h"

#include <opencv2/imgcodecs.hpp>

#include "gtest/gtest.h"
#include "lib/eval/miss_figure.h"
#include "lib/eval/plot.h"
#include "tests/common/scratch_dir.h"

namespace radarplace::eval {
namespace {

int CountColour(const cv::Mat& img, cv::Vec3b bgr) {
  int n = 0;
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x) n += img.at<cv::Vec3b>(y, x) == bgr;
  return n;
}

TEST(Figures, MatchMatrixColoursTruePositivesGreenAndFalseRed) {
  // 2 queries × 3 map scans; query 0 is at map 0, query 1 far from everything.
  std::vector<radar::Pose2D> map = {{0, 0, 0}, {100, 0, 0}, {200, 0, 0}};
  std::vector<radar::Pose2D> query = {{1, 0, 0}, {500, 0, 0}};
  std::vector<float> d = {0.1f, 0.9f, 0.8f, 0.2f, 0.7f, 0.6f};
  MatrixInput in{d.data(), &query, &map};
  const auto matches = MatchesAtThreshold(in, 0.25f);  // (0,0) true, (1,0) false
  ASSERT_EQ(matches.size(), 2u);
  const std::string path = radarplace::testing_util::ScratchPath("match_figure_test.png");
  ASSERT_TRUE(WriteMatchFigure(in, matches, 25, "test", path).ok());
  const cv::Mat img = cv::imread(path);
  ASSERT_FALSE(img.empty());
  const int green = CountColour(img, {0, 200, 0}), red = CountColour(img, {0, 0, 230});
  // Each cell of the 2×3 matrix covers about a sixth of the matrix area: equal areas.
  EXPECT_GT(green, 1000);
  EXPECT_NEAR(green, red, 0.2 * green);
  const auto top = MatchesTopN(in, 1);
  ASSERT_EQ(top.size(), 2u);
  EXPECT_EQ(top[1].map, 0);
}

TEST(Figures, MissMapMarksHitsAndMissesByKind) {
  // A 200 m drive east; one query on it (a hit) and one answered 150 m away (a far miss).
  std::vector<radar::Pose2D> map;
  for (int k = 0; k <= 20; ++k) map.push_back({0, 10.0 * k, 0});
  std::vector<radar::Pose2D> query = {{0, 20, 0}, {0, 180, 0}};
  std::vector<float> d(query.size() * map.size(), 1.0f);
  d[2] = 0.1f;       // query 0 → map 2 (its own place)
  d[21 + 3] = 0.1f;  // query 1 → map 3, 150 m back
  MatrixInput in{d.data(), &query, &map};
  const auto outcomes = ClassifyRecallAtOne(in, Category::kAll, {});
  ASSERT_EQ(outcomes[1].outcome, RecallAtOneOutcome::kAnswerFar);
  const std::string path = radarplace::testing_util::ScratchPath("miss_map_test.png");
  ASSERT_TRUE(WriteMissMapFigure(in, outcomes, "misses", path).ok());
  const cv::Mat img = cv::imread(path);
  ASSERT_FALSE(img.empty());
  EXPECT_GT(img.cols, 700);
  // Every kind has a legend swatch of the same size; only the hit and the far miss also
  // have a dot on the map.
  const int other = CountColour(img, {0, 140, 255}), far = CountColour(img, {0, 0, 220});
  const int hit = CountColour(img, {150, 210, 150});
  EXPECT_GT(other, 0);
  EXPECT_GT(far, other + 10);
  EXPECT_GT(hit, other + 2);
  const std::vector<QueryOutcome> short_list(1);
  const absl::Status wrong = WriteMissMapFigure(in, short_list, "misses", path);
  EXPECT_FALSE(wrong.ok());
  EXPECT_NE(wrong.message().find("1 outcomes for 2 queries"), std::string::npos);
}

TEST(Figures, ChartsRejectUnwritablePaths) {
  LineChart chart;
  chart.series.push_back({"a", {0, 1}, {0, 1}});
  EXPECT_FALSE(WriteLineChart(chart, "/nonexistent-dir/x.png").ok());
  BarChart bars{"t", "y", {"g"}, {"s"}, {{0.5}}, 1};
  const std::string ok = radarplace::testing_util::ScratchPath("bar_test.png");
  ASSERT_TRUE(WriteBarChart(bars, ok).ok());
  const cv::Mat img = cv::imread(ok);
  EXPECT_EQ(img.cols, 1000);
  EXPECT_EQ(img.rows, 600);
  EXPECT_FALSE(WriteBarChart(bars, "/nonexistent-dir/y.png").ok());
}

}  // namespace
}  // namespace radarplace::eval
