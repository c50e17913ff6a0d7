#include <gtest/gtest.h>

#include <cmath>

#include "client/latency_recorder.h"
#include "client/recall_summary.h"

namespace radarplace::client {
namespace {

TEST(LatencyRecorderTest, NearestRankPercentiles) {
  LatencyRecorder recorder;
  for (int i = 100; i >= 1; --i) recorder.Add(i / 1000.0);  // 1..100 ms, unsorted
  const LatencySummary s = recorder.Summarize();
  EXPECT_EQ(s.count, 100u);
  EXPECT_DOUBLE_EQ(s.p50_s, 0.050);
  EXPECT_DOUBLE_EQ(s.p90_s, 0.090);
  EXPECT_DOUBLE_EQ(s.p99_s, 0.099);
  EXPECT_DOUBLE_EQ(s.max_s, 0.100);
  EXPECT_NEAR(s.mean_s, 0.0505, 1e-12);
  EXPECT_EQ(LatencyRecorder().Summarize().count, 0u);
  EXPECT_DOUBLE_EQ(NearestRankQuantile({0.5}, 0.99), 0.5);
}

radar::Pose2D P(double x, double y, double yaw) { return radar::Pose2D{x, y, yaw}; }

TEST(RecallSummaryTest, ExactDenominatorsSplitByHeading) {
  // Map: a road driven east (yaw 0) at x=0..100, and back west at x=200.
  std::vector<radar::Pose2D> map = {P(0, 0, 0), P(50, 0, 0), P(100, 0, 0), P(200, 0, M_PI)};
  std::vector<QueryOutcome> q(5);
  q[0] = {P(1, 0, 0.1), P(0, 0, 0), true};          // rpt, correct, accepted
  q[1] = {P(52, 0, 0), P(200, 0, M_PI), false};     // rpt eligible, wrong
  q[2] = {P(201, 0, 0), P(200, 0, M_PI), true};     // rev (driven the other way), correct
  q[3] = {P(1000, 0, 0), P(0, 0, 0), false};        // no map place within 25 m: not counted
  q[4] = {P(99, 0, 0), std::nullopt, false};        // no candidates: rpt eligible, wrong
  const RecallSummary s = SummarizeRecall(q, map);
  EXPECT_TRUE(s.exact_denominators);
  EXPECT_EQ(s.all.eligible, 4u);
  EXPECT_EQ(s.all.correct, 2u);
  EXPECT_EQ(s.rpt.eligible, 3u);
  EXPECT_EQ(s.rpt.correct, 1u);
  EXPECT_EQ(s.rev.eligible, 1u);
  EXPECT_EQ(s.rev.correct, 1u);
  EXPECT_EQ(s.queries, 5u);
  EXPECT_EQ(s.accepted, 2u);
  EXPECT_EQ(s.accepted_correct, 2u);
  EXPECT_DOUBLE_EQ(s.acceptance_rate(), 0.4);
  EXPECT_NE(FormatRecall(s).find("all 0.500 (2/4)"), std::string::npos) << FormatRecall(s);
}

TEST(RecallSummaryTest, ARoadTaughtBothWaysCountsAsRptAndAnyNearMatchIsRight) {
  // Both directions mapped at the same spot; a query driving east is `rpt` (one of its
  // true places was driven its way), not `rev`, and its match to the westbound place,
  // 2 m away, is right.
  std::vector<radar::Pose2D> map = {P(0, 0, 0), P(0, 3, M_PI), P(300, 0, M_PI)};
  std::vector<QueryOutcome> q = {{P(0, 1, 0), P(0, 3, M_PI), true},
                                 {P(300, 1, 0), P(0, 0, 0), false},   // rev only, wrong
                                 {P(301, 1, 0), P(300, 0, M_PI), false}};  // rev only, right
  const RecallSummary s = SummarizeRecall(q, map);
  EXPECT_EQ(s.all.eligible, 3u);
  EXPECT_EQ(s.all.correct, 2u);
  EXPECT_EQ(s.rpt.eligible, 1u);
  EXPECT_EQ(s.rpt.correct, 1u);
  EXPECT_EQ(s.rev.eligible, 2u);
  EXPECT_EQ(s.rev.correct, 1u);
  EXPECT_EQ(s.rpt.eligible + s.rev.eligible, s.all.eligible);
}

TEST(RecallSummaryTest, WithoutMapUsesMatchHeading) {
  std::vector<QueryOutcome> q = {{P(0, 0, 0), P(3, 0, 0.2), true},
                                 {P(0, 0, 0), P(3, 0, 3.0), false},
                                 {P(0, 0, 0), P(300, 0, 0), false}};
  const RecallSummary s = SummarizeRecall(q, {});
  EXPECT_FALSE(s.exact_denominators);
  EXPECT_EQ(s.all.eligible, 3u);
  EXPECT_EQ(s.all.correct, 2u);
  EXPECT_EQ(s.rpt.eligible, 2u);
  EXPECT_EQ(s.rev.eligible, 1u);
  EXPECT_EQ(s.rev.correct, 1u);
}

TEST(RecallSummaryTest, HeadingWrapsAround) {
  EXPECT_TRUE(SameHeading(P(0, 0, 3.1), P(0, 0, -3.1)));
  EXPECT_FALSE(SameHeading(P(0, 0, 0), P(0, 0, M_PI)));
}

}  // namespace
}  // namespace radarplace::client
