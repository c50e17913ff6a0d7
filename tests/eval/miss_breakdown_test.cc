#include "lib/eval/miss_breakdown.h"

#include <cmath>
#include <limits>
#include <random>

#include "gtest/gtest.h"

namespace radarplace::eval {
namespace {

using radar::Pose2D;
constexpr float kInf = std::numeric_limits<float>::infinity();

// A road driven east along y = 0 (m0 at x 0, m1 at x 20) and back west four metres
// north (m2 at x 0), plus a far place m3 at (40, 0) and a very far one m4 at (500, 0).
// Every query heads east, so its rpt truth is the east pass and m2 is masked in rpt.
struct Road {
  std::vector<Pose2D> map = {{0, 0, 0}, {20, 0, 0}, {0, 4, M_PI}, {40, 0, 0}, {500, 0, 0}};
  std::vector<Pose2D> query = {
      {0, 4, 0},     // q0: on the west pass; nearest is m2 (masked in rpt), then m4
      {0, 1, 0},     // q1: nearest is m0, a hit everywhere
      {-20, 0, 0},   // q2: true m0, m2; answered with m3, 60 m away (farther than 50 m)
      {-5, 0, 0},    // q3: true m0, m1 (25 m), m2; answered with m3, 45 m away
      {-19, 10, 0},  // q4: rpt truth only m0, 21.5 m away; scored nothing
  };
  std::vector<float> d = {
      0.9f, 0.8f, 0.1f, 0.7f, 0.2f,  //
      0.1f, 0.5f, 0.4f, 0.3f, 0.9f,  //
      0.6f, 0.9f, 0.7f, 0.2f, 0.8f,  //
      0.6f, 0.9f, 0.7f, 0.2f, 0.8f,  //
      kInf, kInf, kInf, kInf, kInf,
  };
  MatrixInput input() const { return {d.data(), &query, &map}; }
};

TEST(MissBreakdown, RptMissAnsweredByTheOtherPassIsCountedApart) {
  Road r;
  const MissBreakdown rpt = BreakDownMisses(r.input(), Category::kRpt, {});
  EXPECT_EQ(rpt.queries, 5);
  EXPECT_EQ(rpt.misses, 4);                     // all but q1
  EXPECT_EQ(rpt.answered_by_other_category, 1);  // q0: m2 is the west pass
  EXPECT_EQ(rpt.answer_near, 1);                // q3: m3 at 45 m
  EXPECT_EQ(rpt.answer_far, 2);                 // q2: m3 at 60 m; q4: nothing scored
  EXPECT_EQ(rpt.at_truth_edge, 2);              // q2 and q4: nearest rpt truth 20, 21.5 m
}

TEST(MissBreakdown, EachQueryKeepsItsOutcomeAnswerAndDistances) {
  Road r;
  const std::vector<QueryOutcome> rpt = ClassifyRecallAtOne(r.input(), Category::kRpt, {});
  ASSERT_EQ(rpt.size(), 5u);
  EXPECT_EQ(rpt[0].outcome, RecallAtOneOutcome::kAnsweredByOtherCategory);
  EXPECT_EQ(rpt[0].answer, 4);  // the first unmasked answer, 500 m away
  EXPECT_NEAR(rpt[0].answer_error_m, std::hypot(500.0, 4.0), 1e-9);
  EXPECT_NEAR(rpt[0].nearest_truth_m, 4.0, 1e-9);
  EXPECT_EQ(rpt[1].outcome, RecallAtOneOutcome::kHit);
  EXPECT_EQ(rpt[1].answer, 0);
  EXPECT_EQ(rpt[2].outcome, RecallAtOneOutcome::kAnswerFar);
  EXPECT_NEAR(rpt[2].answer_error_m, 60.0, 1e-9);
  EXPECT_EQ(rpt[3].outcome, RecallAtOneOutcome::kAnswerNear);
  EXPECT_EQ(rpt[3].answer, 3);
  EXPECT_EQ(rpt[4].outcome, RecallAtOneOutcome::kAnswerFar);
  EXPECT_EQ(rpt[4].answer, -1);
  EXPECT_TRUE(std::isinf(rpt[4].answer_error_m));
  EXPECT_NEAR(rpt[4].nearest_truth_m, std::hypot(19.0, 10.0), 1e-9);
  EXPECT_STREQ(OutcomeName(rpt[0].outcome), "other_category");
  // A query with no true place of the category is not counted.
  std::vector<Pose2D> far_query = {{2000, 0, 0}};
  std::vector<float> row = {0.1f, 0.2f, 0.3f, 0.4f, 0.5f};
  const auto none = ClassifyRecallAtOne({row.data(), &far_query, &r.map}, Category::kAll, {});
  EXPECT_EQ(none[0].outcome, RecallAtOneOutcome::kNotCounted);
  EXPECT_FALSE(IsMiss(none[0].outcome));
}

TEST(MissBreakdown, AllCategoryMasksNothing) {
  Road r;
  const MissBreakdown all = BreakDownMisses(r.input(), Category::kAll, {});
  EXPECT_EQ(all.queries, 5);
  // q0's answer m2 is true once nothing is masked; q1 hits too.
  EXPECT_EQ(all.misses, 3);
  EXPECT_EQ(all.answered_by_other_category, 0);
  EXPECT_EQ(all.answer_near, 1);
  EXPECT_EQ(all.answer_far, 2);
  // q2's nearest truth (m0) is 20 m away, q4's (m2, heading the other way) 19.9 m.
  EXPECT_EQ(all.at_truth_edge, 2);
}

TEST(MissBreakdown, RevQueriesAreThoseNearAPassOfTheOtherHeading) {
  Road r;
  const MissBreakdown rev = BreakDownMisses(r.input(), Category::kRev, {});
  // m2 is within 25 m of q0, q1, q2, q3 and q4 at the opposite heading.
  EXPECT_EQ(rev.queries, 5);
  // q0 hits (m2 first); q1's nearest is m0, a masked rpt pass, so the answer is m3.
  EXPECT_EQ(rev.misses, 4);
  EXPECT_EQ(rev.answered_by_other_category, 1);  // q1
  EXPECT_EQ(rev.answer_near, 1);                 // q3: m3 at 45 m
  EXPECT_EQ(rev.answer_far, 2);                  // q2: m3 at 60 m; q4: nothing scored
}

TEST(MissBreakdown, MissesAgreeWithRecallAtOne) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> pos(0, 300), yaw(-M_PI, M_PI);
  std::uniform_real_distribution<float> dist(0, 1);
  std::vector<Pose2D> map(60), query(45);
  for (auto& p : map) p = {pos(rng), pos(rng) / 10, yaw(rng)};
  for (auto& p : query) p = {pos(rng), pos(rng) / 10, yaw(rng)};
  // Coarse distances, so ties are common and broken by map index; a few never scored.
  std::vector<float> d(query.size() * map.size());
  for (auto& v : d) v = std::round(dist(rng) * 10) / 10;
  for (size_t k = 3; k < d.size(); k += 97) d[k] = kInf;
  for (size_t k = 5; k < d.size(); k += 131) d[k] = std::nanf("");
  const MatrixInput in{d.data(), &query, &map};
  EvalOptions o;
  for (Category c : kAllCategories) {
    const MissBreakdown m = BreakDownMisses(in, c, o);
    const RecallAtNResult rn = RecallAtN(in, c, o);
    ASSERT_GT(m.queries, 10) << CategoryName(c);
    EXPECT_EQ(m.queries, rn.num_queries) << CategoryName(c);
    EXPECT_EQ(m.misses, m.queries - std::llround(rn.recall[0] * rn.num_queries))
        << CategoryName(c);
    EXPECT_EQ(m.misses, m.answered_by_other_category + m.answer_near + m.answer_far)
        << CategoryName(c);
  }
}

}  // namespace
}  // namespace radarplace::eval
