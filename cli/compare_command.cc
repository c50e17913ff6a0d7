// radarplace compare: evaluation folders side by side — one Markdown table of Recall@1,
// Recall@P and AUC, their mean, and against paired baselines the mean difference and
// the exact McNemar test of each Recall@1 difference.
#include <cstdio>
#include <fstream>

#include "cli/command.h"
#include "lib/common/arg_parser.h"
#include "lib/eval/metrics_summary.h"

namespace radarplace::cli {
namespace {

int RunCompare(const std::vector<std::string>& args) {
  ArgParser parser("radarplace compare",
                   "Compare evaluation folders written by `radarplace eval` (their metrics.json). "
                   "Against baselines it also tests each Recall@1 difference query by query "
                   "(exact McNemar, from the folders' misses.csv).");
  parser.List("runs", "DIR", "evaluation folders (or metrics.json files)", true)
      .List("baselines", "DIR",
            "evaluation folders paired with --runs in order, each on the same map and query")
      .Option("out", "FILE", "also write the table to this Markdown file");
  if (auto exit_code = parser.ParseOrExitCode(args)) return *exit_code;
  std::vector<eval::MetricsSummary> runs, baselines;
  for (auto [flag, out] : {std::pair{"runs", &runs}, std::pair{"baselines", &baselines}}) {
    if (!parser.Has(flag)) continue;
    for (const std::string& dir : parser.GetList(flag)) {
      auto s = eval::ReadMetricsSummary(dir);
      if (!s.ok()) return parser.Failure(s.status());
      out->push_back(std::move(*s));
    }
  }
  auto table = eval::CompareTable(runs, baselines);
  if (!table.ok()) return parser.Failure(table.status());
  if (!baselines.empty()) {
    // Whether each difference of Recall@1 is more than chance, from the per-query outcomes.
    auto paired = eval::PairedRecallTable(runs, baselines);
    if (paired.ok()) {
      *table += "\n" + *paired;
    } else if (paired.status().code() == absl::StatusCode::kNotFound) {
      std::fprintf(stderr, "radarplace compare: no paired test: %s\n",
                   std::string(paired.status().message()).c_str());
    } else {
      return parser.Failure(paired.status());
    }
  }
  std::fputs(table->c_str(), stdout);
  if (parser.Has("out")) {
    const std::string path = parser.Get("out");
    std::ofstream f(path, std::ios::trunc);
    f << *table;
    f.close();
    if (!f) return parser.Failure(absl::UnavailableError(path + ": cannot write"));
  }
  return 0;
}

}  // namespace
}  // namespace radarplace::cli

RADARPLACE_COMMAND(compare, "compare",
                   "compare evaluation folders: Recall@1, Recall@P, AUC, means, differences, "
                   "paired tests",
                   radarplace::cli::RunCompare);
