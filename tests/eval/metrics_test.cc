#include "lib/eval/metrics.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>
#include <sstream>
#include <unistd.h>

#include "gtest/gtest.h"
#include "tests/common/scratch_dir.h"

namespace radarplace::eval {
namespace {

using radar::Pose2D;

// The worked example (see the comments for the hand computation):
// map m0 (0,0), m1 (100,0), m2 (200,0), m3 (1000,0), all heading 0;
// q0 (5,0) heading 0 → true rpt pair with m0; q1 (100,5) heading π → true rev pair
// with m1; q2 (500,0) has no map scan within 50 m and is never counted in Recall@N.
struct Worked {
  std::vector<Pose2D> map = {{0, 0, 0}, {100, 0, 0}, {200, 0, 0}, {1000, 0, 0}};
  std::vector<Pose2D> query = {{5, 0, 0}, {100, 5, M_PI}, {500, 0, 0}};
  std::vector<float> d = {0.10f, 0.50f, 0.90f, 0.30f,    //
                          0.60f, 0.45f, 0.40f, 0.80f,    //
                          0.70f, 0.35f, 0.15f, 0.95f};
  MatrixInput input() const { return {d.data(), &query, &map}; }
};

TEST(Metrics, LabelPairDecomposition) {
  const Pose2D a{0, 0, 0}, b{3, 4, 0.1}, back{3, 4, M_PI - 0.1}, far{30, 0, 0};
  EXPECT_EQ(LabelPair(a, b, Category::kAll, 25, 90), PairLabel::kTrue);
  EXPECT_EQ(LabelPair(a, b, Category::kRpt, 25, 90), PairLabel::kTrue);
  EXPECT_EQ(LabelPair(a, b, Category::kRev, 25, 90), PairLabel::kMasked);
  EXPECT_EQ(LabelPair(a, back, Category::kRpt, 25, 90), PairLabel::kMasked);
  EXPECT_EQ(LabelPair(a, back, Category::kRev, 25, 90), PairLabel::kTrue);
  EXPECT_EQ(LabelPair(a, far, Category::kRev, 25, 90), PairLabel::kFalse);
  EXPECT_EQ(LabelPair(a, far, Category::kAll, 50, 90), PairLabel::kTrue);
  // Heading wraps: 179° vs −179° differ by 2°, so that is a repeat.
  const Pose2D p{0, 0, 179 * M_PI / 180}, m{1, 0, -179 * M_PI / 180};
  EXPECT_EQ(LabelPair(p, m, Category::kRpt, 25, 90), PairLabel::kTrue);
}

TEST(Metrics, RecallAtNWorkedExample) {
  Worked w;
  EvalOptions o;
  o.max_n = 4;
  auto all = RecallAtN(w.input(), Category::kAll, o);
  EXPECT_EQ(all.num_queries, 2);  // q2 has no true map scan
  EXPECT_DOUBLE_EQ(all.recall[0], 0.5);  // q0 hits at rank 1; q1's first is m2 (0.40)
  EXPECT_DOUBLE_EQ(all.recall[1], 1.0);
  EXPECT_DOUBLE_EQ(all.recall[3], 1.0);
  auto rpt = RecallAtN(w.input(), Category::kRpt, o);
  EXPECT_EQ(rpt.num_queries, 1);
  EXPECT_DOUBLE_EQ(rpt.recall[0], 1.0);
  auto rev = RecallAtN(w.input(), Category::kRev, o);
  EXPECT_EQ(rev.num_queries, 1);
  EXPECT_DOUBLE_EQ(rev.recall[0], 0.0);
  EXPECT_DOUBLE_EQ(rev.recall[1], 1.0);
  // With a 190° threshold every true pair is a repeat: rev has nothing to count.
  o.rpt_max_heading_deg = 190;
  EXPECT_EQ(RecallAtN(w.input(), Category::kRev, o).num_queries, 0);
  EXPECT_EQ(RecallAtN(w.input(), Category::kRpt, o).num_queries, 2);
}

TEST(Metrics, PrecisionRecallWorkedExampleAll) {
  // Sorted samples: .10T .15F .30F .35F .40F .45T then 6 false.
  // Points (P, R): (1, ½) (½, ½) (⅓, ½) (¼, ½) (⅕, ½) (⅓, 1) (2/7, 1) … (2/12, 1).
  Worked w;
  EvalOptions o;
  auto s = PrecisionRecall(w.input(), Category::kAll, 25, o);
  EXPECT_EQ(s.num_samples, 12);
  EXPECT_EQ(s.num_positives, 2);
  ASSERT_EQ(s.curve.size(), 12u);
  EXPECT_DOUBLE_EQ(s.curve[0].precision, 1.0);
  EXPECT_DOUBLE_EQ(s.curve[0].recall, 0.5);
  EXPECT_FLOAT_EQ(s.curve[5].threshold, 0.45f);
  EXPECT_NEAR(s.curve[5].precision, 1.0 / 3, 1e-12);
  EXPECT_DOUBLE_EQ(s.curve[5].recall, 1.0);
  // Recall@P for 50, 80, 95, 98, 99 %: only the first point has precision ≥ ½.
  for (double r : s.recall_at_p) EXPECT_DOUBLE_EQ(r, 0.5);
  EXPECT_FLOAT_EQ(s.threshold_at_p[1], 0.10f);
  EXPECT_NEAR(s.f1, 2.0 / 3, 1e-12);            // at (1, ½)
  EXPECT_NEAR(s.f2, 5.0 / 7, 1e-12);            // at (⅓, 1): 5·⅓/(4·⅓ + 1)
  EXPECT_NEAR(s.f0_5, 1.25 * 0.5 / 0.75, 1e-12);  // at (1, ½)
  // AUC: (0,1)→(½,1) = ½, then R ½→1 while P goes ⅕→⅓: ½·(⅕+⅓)/2 = 2/15.
  EXPECT_NEAR(s.auc, 0.5 + 2.0 / 15, 1e-12);
  EXPECT_NEAR(s.average_precision, 0.5 + 0.5 / 3, 1e-12);
}

TEST(Metrics, PrecisionRecallWorkedExampleDecomposed) {
  Worked w;
  EvalOptions o;
  auto rpt = PrecisionRecall(w.input(), Category::kRpt, 25, o);
  EXPECT_EQ(rpt.num_samples, 11);  // (q1, m1) masked
  EXPECT_EQ(rpt.num_positives, 1);
  EXPECT_DOUBLE_EQ(rpt.recall_at_p[4], 1.0);
  EXPECT_DOUBLE_EQ(rpt.f1, 1.0);
  EXPECT_DOUBLE_EQ(rpt.auc, 1.0);
  auto rev = PrecisionRecall(w.input(), Category::kRev, 25, o);
  EXPECT_EQ(rev.num_samples, 11);  // (q0, m0) masked
  EXPECT_EQ(rev.num_positives, 1);
  // Sorted: .15F .30F .35F .40F .45T: the only point with recall has precision ⅕.
  EXPECT_DOUBLE_EQ(rev.recall_at_p[0], 0.0);
  EXPECT_NEAR(rev.f1, 2 * 0.2 / 1.2, 1e-12);
  EXPECT_NEAR(rev.auc, 0.1, 1e-12);
  EXPECT_NEAR(rev.average_precision, 0.2, 1e-12);
}

TEST(Metrics, NonFiniteDistancesAreNeverPredictedButStillCountAsPositives) {
  std::vector<std::pair<float, bool>> samples = {
      {0.1f, true}, {INFINITY, true}, {0.2f, false}, {INFINITY, false}};
  auto s = SummarisePr(samples, 2, {0.5});
  ASSERT_EQ(s.curve.size(), 2u);
  EXPECT_DOUBLE_EQ(s.curve.back().recall, 0.5);
  EXPECT_DOUBLE_EQ(s.recall_at_p[0], 0.5);
}

TEST(Metrics, EvaluateCoversCategoriesAndBoundaries) {
  Worked w;
  auto e = Evaluate(w.input());
  EXPECT_EQ(e.recall_at_n.size(), 3u);
  EXPECT_EQ(e.pr.size(), 6u);
  ASSERT_NE(e.Pr(Category::kRev, 50), nullptr);
  EXPECT_EQ(e.Pr(Category::kRev, 50)->num_positives, 1);
  EXPECT_EQ(e.Pr(Category::kAll, 75), nullptr);
  auto top = TopMatches(w.input(), 2);
  ASSERT_EQ(top.size(), 3u);
  EXPECT_EQ(top[1], (std::vector<int64_t>{2, 1}));
  EXPECT_EQ(top[2], (std::vector<int64_t>{2, 1}));
}

// Precision, recall, AUC and AP against scikit-learn on a few hundred random pairs with ties.
TEST(Metrics, MatchesScikitLearnOracle) {
  const std::string python = "/usr/bin/python3";
  if (access(python.c_str(), X_OK) != 0) GTEST_SKIP() << python << " not found";
  std::mt19937 rng(42);
  std::uniform_real_distribution<float> u(0, 1);
  std::vector<std::pair<float, bool>> samples;
  int64_t positives = 0;
  for (int i = 0; i < 400; ++i) {
    const bool t = u(rng) < 0.3f;
    // Positives tend to be closer; rounding to 1/50 creates ties.
    const float d = std::round((t ? 0.6f * u(rng) : 0.3f + 0.7f * u(rng)) * 50) / 50;
    samples.emplace_back(d, t);
    positives += t;
  }
  const std::string csv = radarplace::testing_util::ScratchPath("pr_oracle_input.csv");
  {
    std::ofstream f(csv);
    for (const auto& [d, t] : samples) f << d << "," << int(t) << "\n";
  }
  const std::string cmd = python + " " + RADARPLACE_SOURCE_DIR +
                          "/tests/eval/sklearn_pr_oracle.py " + csv + " 2>&1";
  FILE* pipe = popen(cmd.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  std::string out;
  char buf[4096];
  while (size_t n = fread(buf, 1, sizeof buf, pipe)) out.append(buf, n);
  ASSERT_EQ(pclose(pipe), 0) << out;

  double auc = -1, ap = -1;
  std::vector<PrPoint> oracle;
  std::istringstream lines(out);
  std::string key;
  while (lines >> key) {
    if (key == "auc") lines >> auc;
    else if (key == "ap") lines >> ap;
    else if (key == "point") {
      PrPoint p;
      lines >> p.threshold >> p.precision >> p.recall;
      oracle.push_back(p);
    } else FAIL() << "unexpected oracle output: " << out;
  }
  std::sort(oracle.begin(), oracle.end(),
            [](const PrPoint& a, const PrPoint& b) { return a.threshold < b.threshold; });

  auto s = SummarisePr(samples, positives, {0.5, 0.8});
  ASSERT_EQ(s.curve.size(), oracle.size());
  for (size_t i = 0; i < oracle.size(); ++i) {
    EXPECT_NEAR(s.curve[i].threshold, oracle[i].threshold, 1e-6) << i;
    EXPECT_NEAR(s.curve[i].precision, oracle[i].precision, 1e-9) << i;
    EXPECT_NEAR(s.curve[i].recall, oracle[i].recall, 1e-9) << i;
  }
  EXPECT_NEAR(s.auc, auc, 1e-9);
  EXPECT_NEAR(s.average_precision, ap, 1e-9);
}

}  // namespace
}  // namespace radarplace::eval
