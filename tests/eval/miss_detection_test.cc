#include "lib/eval/miss_detection.h"

#include <cmath>
#include <vector>

#include "gtest/gtest.h"

namespace radarplace::eval {
namespace {

using O = RecallAtOneOutcome;

std::vector<QueryOutcome> Outcomes(const std::vector<O>& kinds) {
  std::vector<QueryOutcome> out(kinds.size());
  for (size_t q = 0; q < kinds.size(); ++q) out[q].outcome = kinds[q];
  return out;
}

TEST(MissDetectionTest, HandCaseWithATieAndAnUncountedQuery) {
  // Misses 0.9 and 0.4 against hits 0.1, 0.4 and 0.2: 0.9 is above all three (3 pairs),
  // 0.4 is above two and ties one (2.5): 5.5 of 6 pairs. The uncounted query's large
  // score must not count.
  const auto outcomes = Outcomes({O::kAnswerFar, O::kHit, O::kAnsweredByOtherCategory, O::kHit,
                                  O::kNotCounted, O::kHit});
  const std::vector<float> score = {0.9f, 0.1f, 0.4f, 0.4f, 100.0f, 0.2f};
  auto auroc = MissDetectionAuroc(score, outcomes);
  ASSERT_TRUE(auroc.has_value());
  EXPECT_NEAR(*auroc, 5.5 / 6.0, 1e-12);
}

TEST(MissDetectionTest, PerfectInvertedAndUninformativeScores) {
  const auto outcomes = Outcomes({O::kHit, O::kAnswerNear, O::kHit, O::kAnswerFar});
  EXPECT_DOUBLE_EQ(*MissDetectionAuroc({0.1f, 0.8f, 0.2f, 0.9f}, outcomes), 1.0);
  EXPECT_DOUBLE_EQ(*MissDetectionAuroc({0.8f, 0.1f, 0.9f, 0.2f}, outcomes), 0.0);
  EXPECT_DOUBLE_EQ(*MissDetectionAuroc({0.3f, 0.3f, 0.3f, 0.3f}, outcomes), 0.5);
}

TEST(MissDetectionTest, NothingToTellApart) {
  EXPECT_FALSE(MissDetectionAuroc({0.1f, 0.2f}, Outcomes({O::kHit, O::kHit})).has_value());
  EXPECT_FALSE(
      MissDetectionAuroc({0.1f, 0.2f}, Outcomes({O::kAnswerFar, O::kNotCounted})).has_value());
  EXPECT_FALSE(MissDetectionAuroc({0.1f}, Outcomes({O::kHit, O::kAnswerFar})).has_value());
}

TEST(MissDetectionTest, AnswerDistancesReadTheAnswersCells) {
  const std::vector<float> d = {0.5f, 0.2f, 0.7f,   // query 0
                                0.9f, 0.3f, 0.1f};  // query 1
  const std::vector<radar::Pose2D> q(2), m(3);
  MatrixInput in{d.data(), &q, &m};
  auto outcomes = Outcomes({O::kHit, O::kNotCounted});
  outcomes[0].answer = 1;
  const auto a = AnswerDistances(in, outcomes);
  ASSERT_EQ(a.size(), 2u);
  EXPECT_FLOAT_EQ(a[0], 0.2f);
  EXPECT_TRUE(std::isinf(a[1]));  // no answer scored
}

}  // namespace
}  // namespace radarplace::eval
