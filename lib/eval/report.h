// Machine- and human-readable results of an evaluation: metrics.json, matches.csv,
// report.md, the per-method figure set, and the ablation table.
//
// metrics.json (values are fractions in [0, 1]):
//   { "method", "name", "map", "query", "num_queries", "num_map",
//     "boundaries_m": [25, 50], "recall_at_n_boundary_m": 25, "precisions": [0.5, ...],
//     "rpt_max_heading_deg": 90,
//     "recall_at_n":         { "all"|"rpt"|"rev": [R@1, ..., R@25] },
//     "recall_at_n_queries": { cat: counted queries },
//     "recall_at_p":         { cat: { "25": { "50": r, "80": r, ... }, "50": {...} } },
//     "f_scores":            { cat: { "25": { "f0.5": f, "f1": f, "f2": f }, ... } },
//     "auc":                 { cat: { "25": a, "50": a } },
//     "average_precision":   { cat: { "25": ap, "50": ap } },
//     "positives":           { cat: { "25": true pairs, ... } } }
// matches.csv: header `query_timestamp,rank,map_timestamp,distance`, the top 25 (finite)
// map scans of every query, rank from 1.
//
// Thread-compatible.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "lib/eval/metrics.h"

namespace radarplace::eval {

// One evaluated method with everything needed to report it.
struct MethodResult {
  std::string name;    // shown in tables and legends, e.g. "KL-vTR2", "SC"
  std::string method;  // kl | cosine | l2 | symmetric_kl | expected_cosine | scancontext
  std::string map_dir, query_dir;
  std::vector<int64_t> map_timestamps, query_timestamps;
  std::vector<radar::Pose2D> map_poses, query_poses;
  std::vector<float> distances;  // query-major nq × nm
  Evaluation evaluation;
  double seconds = 0;  // time spent describing and matching
  std::vector<std::string> notes;  // settings and diagnostics listed in report.md
  // Per query: the mean variance of its as-driven family (what the map service's
  // uncertainty gate judges), for methods that score families; else empty. metrics.json
  // and report.md then say how well it, and the answer's distance, tell misses from hits
  // (miss_detection.h).
  std::vector<float> query_uncertainty;
  MatrixInput input() const { return {distances.data(), &query_poses, &map_poses}; }
};

absl::Status WriteMetricsJson(const MethodResult& r, const std::string& path);
absl::Status WriteMatchesCsv(const MethodResult& r, const std::string& path, int top_n = 25);

// A Markdown table, one row per method: Recall@1/5/10/25, Recall@P at each precision,
// F0.5/F1/F2, AUC (all, at `boundary_m`), and rpt / rev Recall@1 and AUC.
std::string MetricsTable(const std::vector<const MethodResult*>& results, double boundary_m);

// Into `dir` (created if missing): metrics.json; matches.csv; misses.csv, each category's
// counted queries with their Recall@1 outcome (miss_breakdown.h), the answer's map
// timestamp and its error (both empty when no unmasked map scan was scored) and the
// distance to the query's nearest true map scan of the category, in metres; the figures
// ground_truth.png, ground_truth_rpt.png, ground_truth_rev.png, distance_matrix.png,
// matches_recall_at_p80.png, matches_recall_at_n25.png, pr_curves.png (25 m and 50 m,
// all/rpt/rev), recall_at_n.png (all/rpt/rev), misses_{all,rpt,rev}.png (miss_figure.h);
// and report.md, the inputs, tables per boundary and category and figure links.
absl::Status WriteEvalOutputs(const MethodResult& r, const std::string& dir);

// Ablation: bar charts across methods (ablation_recall_at_p.png, ablation_recall_at_n.png,
// ablation_f_scores.png, ablation_auc.png, ablation_decomposition.png), the combined
// PR / Recall@N figures, and ablation.md with the table; all into `dir`.
absl::Status WriteAblationOutputs(const std::vector<const MethodResult*>& results,
                                  const std::string& dir, const std::string& preamble);

}  // namespace radarplace::eval
