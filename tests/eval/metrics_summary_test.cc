#include "lib/eval/metrics_summary.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "gtest/gtest.h"
#include "lib/eval/miss_breakdown.h"
#include "lib/eval/report.h"
#include "tests/common/scratch_dir.h"

namespace radarplace::eval {
namespace {

using radar::Pose2D;

// A small evaluated method: map along a road, queries on it and one backwards.
MethodResult Evaluated(const std::string& map_dir, const std::string& query_dir, float bias) {
  MethodResult r;
  r.name = "kl";
  r.method = "kl";
  r.map_dir = map_dir;
  r.query_dir = query_dir;
  for (int k = 0; k < 8; ++k) {
    r.map_poses.push_back({0, 10.0 * k, 0});
    r.map_timestamps.push_back(1000 + k);
  }
  for (int k = 0; k < 6; ++k) {
    r.query_poses.push_back({1, 10.0 * k + 3, k == 5 ? M_PI : 0.0});
    r.query_timestamps.push_back(2000 + k);
  }
  for (size_t i = 0; i < r.query_poses.size(); ++i) {
    for (size_t j = 0; j < r.map_poses.size(); ++j) {
      // Near in space is near in distance, but query 2 prefers map 7.
      float d = static_cast<float>(std::abs(r.query_poses[i].y - r.map_poses[j].y)) / 10 + bias;
      if (i == 2 && j == 7) d = 0.01f;
      r.distances.push_back(d);
    }
  }
  r.evaluation = Evaluate(r.input(), {});
  return r;
}

std::string WriteRun(const MethodResult& r, const std::string& name) {
  const std::string dir = radarplace::testing_util::ScratchPath(name);
  std::filesystem::create_directories(dir);
  EXPECT_TRUE(WriteMetricsJson(r, dir + "/metrics.json").ok());
  return dir;
}

TEST(MetricsSummary, ReadsBackWhatTheEvaluationWrote) {
  const MethodResult r = Evaluated("/d/world-a/map", "/d/world-a/query", 0);
  const std::string dir = WriteRun(r, "summary_read");
  auto s = ReadMetricsSummary(dir);
  ASSERT_TRUE(s.ok()) << s.status();
  EXPECT_EQ(s->name, "kl");
  EXPECT_EQ(s->query, "/d/world-a/query");
  EXPECT_EQ(s->boundary_m, 25);
  for (int c = 0; c < 3; ++c) {
    const RecallAtNResult* rn = r.evaluation.RecallN(kAllCategories[c]);
    EXPECT_DOUBLE_EQ(s->recall_at_1[c], rn->recall[0]) << c;
    EXPECT_EQ(s->queries[c], rn->num_queries) << c;
  }
  EXPECT_LT(s->recall_at_1[0], 1.0);  // query 2 misses
  const PrSummary* pr = r.evaluation.Pr(Category::kAll, 25);
  ASSERT_TRUE(s->recall_at_p95.has_value());
  EXPECT_DOUBLE_EQ(*s->recall_at_p95, pr->recall_at_p[2]);  // precisions 50 80 95 98 99
  EXPECT_DOUBLE_EQ(*s->recall_at_p99, pr->recall_at_p[4]);
  EXPECT_DOUBLE_EQ(*s->auc, pr->auc);
  ASSERT_TRUE(s->misses.has_value());
  const MissBreakdown rpt = BreakDownMisses(r.input(), Category::kRpt, {});
  EXPECT_EQ((*s->misses)[1], rpt.misses);
  EXPECT_EQ((*s->answered_by_other_category)[1], rpt.answered_by_other_category);
  // The file itself may be named too.
  EXPECT_TRUE(ReadMetricsSummary(dir + "/metrics.json").ok());
}

TEST(MetricsSummary, ErrorsNameTheFileAndTheField) {
  const std::string dir = radarplace::testing_util::ScratchPath("summary_bad");
  std::filesystem::create_directories(dir);
  auto missing = ReadMetricsSummary(dir + "/nothing");
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.status().message().find(dir + "/nothing"), std::string::npos);
  std::ofstream(dir + "/metrics.json")
      << R"({"name": "kl", "method": "kl", "map": "m", "query": "q",
            "recall_at_n_boundary_m": 25, "recall_at_n": {"all": [0.5], "rev": [0.1]},
            "recall_at_n_queries": {"all": 2, "rpt": 1, "rev": 1}})";
  auto no_rpt = ReadMetricsSummary(dir);
  ASSERT_FALSE(no_rpt.ok());
  EXPECT_NE(no_rpt.status().message().find("metrics.json: field 'recall_at_n.rpt' is missing or "
                                           "not a non-empty list of numbers"),
            std::string::npos)
      << no_rpt.status();
  std::ofstream(dir + "/metrics.json") << "{ not json";
  auto garbled = ReadMetricsSummary(dir);
  ASSERT_FALSE(garbled.ok());
  EXPECT_NE(garbled.status().message().find("metrics.json: not JSON"), std::string::npos)
      << garbled.status();
}

TEST(MetricsSummary, CompareAveragesAndDifferencesPairedRuns) {
  std::vector<MetricsSummary> runs, base;
  for (const char* w : {"a", "b"}) {
    MetricsSummary r;
    r.path = std::string("/e/cand-") + w + "/metrics.json";
    r.name = "kl";
    r.map = std::string("/d/") + w + "/map";
    r.query = std::string("/d/") + w + "/query";
    r.recall_at_1 = {0.96, 0.94, 0.70};
    r.recall_at_p95 = 0.20;
    r.auc = 0.5;
    r.misses = std::array<int64_t, 3>{4, 6, 9};
    r.answered_by_other_category = std::array<int64_t, 3>{0, 2, 7};
    MetricsSummary b = r;
    b.path = std::string("/e/ship-") + w + "/metrics.json";
    b.recall_at_1 = {w[0] == 'a' ? 0.95 : 0.96, 0.93, 0.71};
    b.recall_at_p95 = 0.18;
    runs.push_back(r);
    base.push_back(b);
  }
  auto t = CompareTable(runs, base);
  ASSERT_TRUE(t.ok()) << t.status();
  EXPECT_NE(t->find("| cand-a (kl) — a | 96.00 | 94.00 | 70.00 | 0.200 | - | 0.500 | 2 / 6, "
                    "7 / 9 |"),
            std::string::npos)
      << *t;
  EXPECT_NE(t->find("| **mean of the runs** | 96.00 | 94.00 | 70.00 | 0.200 | - | 0.500 | - |"),
            std::string::npos)
      << *t;
  EXPECT_NE(t->find("| **mean of the baselines** | 95.50 | 93.00 | 71.00 | 0.180 |"),
            std::string::npos)
      << *t;
  // all: (+1 + 0) / 2; rpt +1; rev −1; R@P95 +0.02; R@P99 unknown; AUC +0.
  EXPECT_NE(t->find("| **run − baseline, mean** | +0.50 | +1.00 | -1.00 | +0.020 | - | +0.000 |"),
            std::string::npos)
      << *t;
  base[1].query = "/d/other/query";
  auto unpaired = CompareTable(runs, base);
  ASSERT_FALSE(unpaired.ok());
  EXPECT_NE(unpaired.status().message().find("pair 2"), std::string::npos);
  EXPECT_NE(unpaired.status().message().find("/e/ship-b/metrics.json"), std::string::npos);
  base.pop_back();
  EXPECT_FALSE(CompareTable(runs, base).ok());
  EXPECT_FALSE(CompareTable({}, {}).ok());
}

TEST(MetricsSummary, CompareCommandLine) {
  const std::string cli = std::string(RADARPLACE_BINARY_DIR) + "/cli/radarplace";
  const std::string a = WriteRun(Evaluated("/d/w/map", "/d/w/query", 0), "summary_cli_a");
  const std::string b = WriteRun(Evaluated("/d/w/map", "/d/w/query", 0.05f), "summary_cli_b");
  const std::string out = radarplace::testing_util::ScratchPath("summary_cli.md");
  const std::string cmd =
      cli + " compare --runs " + a + " --baselines " + b + " --out " + out + " 2>&1";
  FILE* pipe = popen(cmd.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  std::string text;
  char buf[512];
  while (fgets(buf, sizeof buf, pipe)) text += buf;
  EXPECT_EQ(pclose(pipe), 0) << text;
  EXPECT_NE(text.find("run − baseline, mean"), std::string::npos) << text;
  // Without the per-query outcomes there is no paired test, and compare says why.
  EXPECT_NE(text.find("no paired test: " + a + "/misses.csv: cannot open"), std::string::npos)
      << text;
  for (const auto& [dir, outcome] : {std::pair{a, "hit"}, std::pair{b, "far"}}) {
    std::ofstream(dir + "/misses.csv")
        << "category,query_timestamp,outcome,answer_map_timestamp,answer_error_m,"
           "nearest_true_m\nall,2000,"
        << outcome << ",1000,3.00,3.00\n";
  }
  FILE* paired = popen(cmd.c_str(), "r");
  ASSERT_NE(paired, nullptr);
  text.clear();
  while (fgets(buf, sizeof buf, paired)) text += buf;
  EXPECT_EQ(pclose(paired), 0) << text;
  EXPECT_NE(text.find("| summary_cli_a against summary_cli_b — w | +1 / −0, p 1.000 |"),
            std::string::npos)
      << text;
  std::ifstream written(out);
  std::string first;
  std::getline(written, first);
  EXPECT_EQ(first.rfind("| run — world |", 0), 0u) << first;
  FILE* bad = popen((cli + " compare --runs " + a + "/missing 2>&1").c_str(), "r");
  ASSERT_NE(bad, nullptr);
  text.clear();
  while (fgets(buf, sizeof buf, bad)) text += buf;
  EXPECT_NE(pclose(bad), 0);
  EXPECT_NE(text.find("radarplace compare: " + a + "/missing"), std::string::npos) << text;
}

}  // namespace
}  // namespace radarplace::eval
