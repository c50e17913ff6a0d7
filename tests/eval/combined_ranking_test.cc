#include "lib/eval/combined_ranking.h"

#include <cmath>
#include <limits>

#include "gtest/gtest.h"

namespace radarplace::eval {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

// Two queries, three map places on a line 100 m apart; query i is at place i.
MethodResult Method(const std::string& name, std::vector<float> d) {
  MethodResult r;
  r.name = name;
  r.map_dir = "/w/map";
  r.query_dir = "/w/query";
  r.map_poses = {{0, 0, 0}, {100, 0, 0}, {200, 0, 0}};
  r.query_poses = {{0, 0, 0}, {100, 0, 0}};
  r.distances = std::move(d);
  r.evaluation = Evaluate(r.input(), {});
  return r;
}

TEST(CombinedRanking, ScaleIsTheMedianNearestDistance) {
  // Rows' nearest: 2, 4 and (third row) 10 → median 4; a row with nothing scored is left out.
  const std::vector<float> d = {2, 5, 3, 4, 9, 9, 10, 11, 12, kInf, kInf, kInf};
  EXPECT_DOUBLE_EQ(NearestDistanceScale(d, 4, 3), 4.0);
  EXPECT_DOUBLE_EQ(NearestDistanceScale({kInf, kInf}, 1, 2), 0.0);
}

TEST(CombinedRanking, MixesScaledDistancesSoEitherMethodCanWin) {
  // First method: scale 1 (nearest 1 and 1); it puts query 1 at place 2 (wrong).
  // Second: scale 100; it puts query 1 at place 1 (right) by a wide margin.
  MethodResult a = Method("a", {1, 5, 9, 6, 2, 1});
  const MethodResult b = Method("b", {100, 900, 900, 900, 100, 800});
  EXPECT_DOUBLE_EQ(a.evaluation.RecallN(Category::kAll)->recall[0], 0.5);
  ASSERT_TRUE(CombineRankings(b, 0.5, {}, &a).ok());
  // Query 1: place 1 → 0.5·2 + 0.5·1 = 1.5; place 2 → 0.5·1 + 0.5·8 = 4.5.
  EXPECT_FLOAT_EQ(a.distances[4], 1.5f);
  EXPECT_FLOAT_EQ(a.distances[5], 4.5f);
  EXPECT_FLOAT_EQ(a.distances[0], 1.0f);  // 0.5·1 + 0.5·1
  EXPECT_DOUBLE_EQ(a.evaluation.RecallN(Category::kAll)->recall[0], 1.0);
  ASSERT_EQ(a.notes.size(), 2u);
  EXPECT_NE(a.notes[0].find("combined with 'b'"), std::string::npos);
  // Each method's own Recall@1 is kept beside the combination's: a 50 %, b 100 %. The
  // queries all lie on the same-direction pass (no reversed ones).
  EXPECT_EQ(a.notes[1], "Recall@1 alone: 'a' all 50.00 / rpt 50.00 / rev – %; 'b' all 100.00 / "
                        "rpt 100.00 / rev – %");
}

TEST(CombinedRanking, WeightsAtTheEndsKeepOneMethodsOrder) {
  const std::vector<float> da = {1, 5, 9, 6, 2, 1}, db = {100, 900, 900, 900, 100, 800};
  MethodResult only_a = Method("a", da), only_b = Method("a", da);
  ASSERT_TRUE(CombineRankings(Method("b", db), 0, {}, &only_a).ok());
  ASSERT_TRUE(CombineRankings(Method("b", db), 1, {}, &only_b).ok());
  for (size_t k = 0; k < da.size(); ++k) {
    EXPECT_FLOAT_EQ(only_a.distances[k], da[k]);        // scale 1
    EXPECT_FLOAT_EQ(only_b.distances[k], db[k] / 100);  // scale 100
  }
}

TEST(CombinedRanking, UnscoredPairsStayUnscoredAndMismatchesAreRefused) {
  MethodResult a = Method("a", {1, kInf, 9, 6, 2, 1});
  ASSERT_TRUE(CombineRankings(Method("b", {1, 1, kInf, 1, 1, 1}), 0.5, {}, &a).ok());
  EXPECT_TRUE(std::isinf(a.distances[1]));
  EXPECT_TRUE(std::isinf(a.distances[2]));

  MethodResult c = Method("c", {1, 5, 9, 6, 2, 1});
  MethodResult other = Method("d", {1, 5, 9, 6, 2, 1});
  other.query_dir = "/elsewhere/query";
  const absl::Status s = CombineRankings(other, 0.5, {}, &c);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("/elsewhere/query"), std::string::npos) << s;
  EXPECT_FLOAT_EQ(c.distances[1], 5.0f);  // unchanged
  EXPECT_FALSE(CombineRankings(Method("d", {1, 5, 9, 6, 2, 1}), 1.5, {}, &c).ok());
  const absl::Status empty =
      CombineRankings(Method("e", {kInf, kInf, kInf, kInf, kInf, kInf}), 0.5, {}, &c);
  ASSERT_FALSE(empty.ok());
  EXPECT_NE(empty.message().find("'e'"), std::string::npos);
}

}  // namespace
}  // namespace radarplace::eval
