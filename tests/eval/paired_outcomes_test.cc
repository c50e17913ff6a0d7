#include "lib/eval/paired_outcomes.h"

#include <filesystem>
#include <fstream>

#include "gtest/gtest.h"
#include "lib/eval/metrics_summary.h"
#include "tests/common/scratch_dir.h"

namespace radarplace::eval {
namespace {

constexpr char kHeader[] =
    "category,query_timestamp,outcome,answer_map_timestamp,answer_error_m,nearest_true_m\n";

// An evaluation folder holding only `csv` as its misses.csv.
std::string Folder(const std::string& name, const std::string& csv) {
  const std::string dir = radarplace::testing_util::ScratchPath(name);
  std::filesystem::create_directories(dir);
  std::ofstream(dir + "/misses.csv") << csv;
  return dir;
}

// Written out from the binomial: 2·Σ_{i ≤ min} C(n, i) / 2^n.
TEST(McNemarExactP, MatchesTheBinomialByHand) {
  EXPECT_NEAR(McNemarExactP(5, 1), 2.0 * (1 + 6) / 64, 1e-14);  // 0.21875
  EXPECT_DOUBLE_EQ(McNemarExactP(1, 5), McNemarExactP(5, 1));
  EXPECT_NEAR(McNemarExactP(0, 4), 2.0 / 16, 1e-15);
  EXPECT_NEAR(McNemarExactP(20, 5), 0.004077315330505371, 1e-12);
  EXPECT_NEAR(McNemarExactP(1000, 900), 0.02310884510890107, 1e-9);
  EXPECT_EQ(McNemarExactP(3, 3), 1.0);  // capped
  EXPECT_EQ(McNemarExactP(0, 0), 1.0);  // no discordant query, no evidence
}

TEST(PairOutcomes, CountsTheDiscordantQueriesPerCategory) {
  // Queries 1..4 in all; 3 and 4 also in rev, 1 and 2 in rpt.
  const std::string run = Folder("paired_run", std::string(kHeader) +
                                                   "all,1,hit,9,0.5,0.5\n"
                                                   "all,2,hit,9,0.5,0.5\n"
                                                   "all,3,far,9,80.0,0.5\n"
                                                   "all,4,hit,9,0.5,0.5\n"
                                                   "rpt,1,hit,9,0.5,0.5\n"
                                                   "rpt,2,hit,9,0.5,0.5\n"
                                                   "rev,3,other_category,9,0.5,0.5\n"
                                                   "rev,4,hit,9,0.5,0.5\n");
  const std::string base = Folder("paired_base", std::string(kHeader) +
                                                     "all,1,near,9,30.0,0.5\n"
                                                     "all,2,far,9,90.0,0.5\n"
                                                     "all,3,hit,9,0.5,0.5\n"
                                                     "all,4,hit,9,0.5,0.5\n"
                                                     "rpt,2,near,9,30.0,0.5\n"
                                                     "rpt,1,hit,9,0.5,0.5\n"
                                                     "rev,4,hit,9,0.5,0.5\n"
                                                     "rev,3,hit,9,0.5,0.5\n");
  auto r = ReadQueryOutcomes(run);
  auto b = ReadQueryOutcomes(base + "/misses.csv");  // the file may be named too
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_TRUE(b.ok()) << b.status();
  auto tests = PairOutcomes(*r, *b);
  ASSERT_TRUE(tests.ok()) << tests.status();
  const McNemar& all = (*tests)[0];
  EXPECT_EQ(all.paired, 4);
  EXPECT_EQ(all.run_only, 2);       // queries 1 and 2
  EXPECT_EQ(all.baseline_only, 1);  // query 3
  EXPECT_DOUBLE_EQ(all.p_value, 1.0);
  EXPECT_EQ((*tests)[1].run_only, 1);
  EXPECT_EQ((*tests)[1].baseline_only, 0);
  EXPECT_DOUBLE_EQ((*tests)[1].p_value, 1.0);  // 2 · ½
  EXPECT_EQ((*tests)[2].run_only, 0);
  EXPECT_EQ((*tests)[2].baseline_only, 1);
  // The run's rev miss of query 3 is answered with a pass of the other category; its
  // other misses and the baseline's are not.
  EXPECT_EQ((*tests)[2].baseline_only_other_category, 1);
  EXPECT_EQ((*tests)[2].run_only_other_category, 0);
  EXPECT_EQ(all.run_only_other_category + all.baseline_only_other_category, 0);
  EXPECT_EQ((*r)[2].at(3), RecallAtOneOutcome::kAnsweredByOtherCategory);
  EXPECT_EQ((*b)[0].at(1), RecallAtOneOutcome::kAnswerNear);

  const McNemar pooled = Pool(all, (*tests)[2]);
  EXPECT_EQ(pooled.paired, 6);
  EXPECT_EQ(pooled.run_only, 2);
  EXPECT_EQ(pooled.baseline_only, 2);
  EXPECT_EQ(pooled.baseline_only_other_category, 1);
  EXPECT_DOUBLE_EQ(pooled.p_value, McNemarExactP(2, 2));
  EXPECT_NEAR(Pool(all, (*tests)[1]).p_value, 2.0 * (1 + 4) / 16, 1e-14);  // +3 / −1

  // A query that one of the pair counts and the other does not is named.
  const std::string other = Folder("paired_other", std::string(kHeader) +
                                                       "all,1,hit,9,0.5,0.5\n"
                                                       "all,2,hit,9,0.5,0.5\n"
                                                       "all,3,hit,9,0.5,0.5\n"
                                                       "all,5,hit,9,0.5,0.5\n"
                                                       "rpt,1,hit,9,0.5,0.5\n"
                                                       "rpt,2,hit,9,0.5,0.5\n"
                                                       "rev,3,hit,9,0.5,0.5\n"
                                                       "rev,4,hit,9,0.5,0.5\n");
  auto o = ReadQueryOutcomes(other);
  ASSERT_TRUE(o.ok());
  auto mismatch = PairOutcomes(*r, *o);
  ASSERT_FALSE(mismatch.ok());
  EXPECT_EQ(mismatch.status().message(),
            "category all: query 4 is counted by the run but not by the baseline");
}

TEST(ReadQueryOutcomes, ErrorsNameTheFileLineAndField) {
  auto missing = ReadQueryOutcomes(radarplace::testing_util::ScratchPath("paired_none"));
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.status().code(), absl::StatusCode::kNotFound);
  EXPECT_NE(missing.status().message().find("paired_none/misses.csv: cannot open"),
            std::string::npos);
  struct Case {
    std::string body, expected;
  };
  for (const Case& c : {
           Case{"query,outcome\n", "line 1: expected the header"},
           Case{std::string(kHeader) + "all,1\n", "line 2: expected at least 3 fields, got 2"},
           Case{std::string(kHeader) + "all,1,hit\nsideways,2,hit\n",
                "line 3: category: expected all, rpt or rev, got 'sideways'"},
           Case{std::string(kHeader) + "all,12x,hit\n",
                "line 2: query_timestamp: expected an integer, got '12x'"},
           Case{std::string(kHeader) + "all,1,maybe\n",
                "line 2: outcome: expected hit, other_category, near or far, got 'maybe'"},
           Case{std::string(kHeader) + "rev,7,hit\nrev,7,far\n",
                "line 3: query 7 appears twice in category rev"},
       }) {
    const std::string dir = Folder("paired_bad", c.body);
    auto read = ReadQueryOutcomes(dir);
    ASSERT_FALSE(read.ok()) << c.body;
    EXPECT_NE(read.status().message().find(dir + "/misses.csv: " + c.expected), std::string::npos)
        << read.status();
  }
}

// The table compare prints: one row per pair, the pooled row, from the files beside
// each metrics.json.
TEST(PairedRecallTable, TestsEachPairAndThePool) {
  std::vector<MetricsSummary> runs, bases;
  for (const char* w : {"a", "b"}) {
    std::string run_csv = kHeader, base_csv = kHeader;
    const int run_only = w[0] == 'a' ? 6 : 1;
    for (int q = 0; q < 10; ++q) {
      const bool run_hit = q < run_only || q == 7 || q == 8;
      const bool base_hit = q == 7 || q == 9;
      for (const char* cat : {"all", "rpt"}) {
        // In rpt the baseline's miss of query 0 is answered by the other category, and so
        // is the run's miss of query 9.
        const bool rpt = std::string(cat) == "rpt";
        run_csv += std::string(cat) + "," + std::to_string(q) + "," +
                   (run_hit ? "hit" : rpt && q == 9 ? "other_category" : "far") + ",1,0,0\n";
        base_csv += std::string(cat) + "," + std::to_string(q) + "," +
                    (base_hit ? "hit" : rpt && q == 0 ? "other_category" : "near") + ",1,0,0\n";
      }
    }
    MetricsSummary r;
    r.map = std::string("/d/") + w + "/map";
    r.query = std::string("/d/") + w + "/query";
    MetricsSummary b = r;
    r.path = Folder(std::string("paired_table_cand_") + w, run_csv) + "/metrics.json";
    b.path = Folder(std::string("paired_table_ship_") + w, base_csv) + "/metrics.json";
    runs.push_back(r);
    bases.push_back(b);
  }
  // Per world: run hits q < run_only, 7, 8; baseline hits 7, 9. Discordant: the run's
  // q < run_only and 8; the baseline's 9. World a: +7 / −1; world b: +2 / −1; rev empty.
  auto t = PairedRecallTable(runs, bases);
  ASSERT_TRUE(t.ok()) << t.status();
  EXPECT_NE(t->find("| paired_table_cand_a against paired_table_ship_a — a | +7 / −1, "
                    "p 0.070 | +7 / −1, p 0.070; other category 1 / 1 | +0 / −0, p 1.000 |"),
            std::string::npos)
      << *t;
  EXPECT_NE(t->find("| **pooled over the pairs** | +9 / −2, p 0.065 | +9 / −2, p 0.065; other "
                    "category 2 / 2 |"),
            std::string::npos)
      << *t;
  EXPECT_FALSE(PairedRecallTable(runs, {}).ok());
  std::filesystem::remove(std::filesystem::path(bases[1].path).parent_path() / "misses.csv");
  auto gone = PairedRecallTable(runs, bases);
  ASSERT_FALSE(gone.ok());
  EXPECT_EQ(gone.status().code(), absl::StatusCode::kNotFound);
}

}  // namespace
}  // namespace radarplace::eval
