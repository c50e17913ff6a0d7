// Evaluations read back: the headline figures of a `metrics.json` that `radarplace eval`
// wrote, and a Markdown table comparing several of them, with their mean and, against
// paired baselines (the same map and query forays), the mean difference: a candidate
// against a baseline over several worlds in one table.
//
// Thread-compatible; reads files only.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"

namespace radarplace::eval {

struct MetricsSummary {
  std::string path;  // the metrics.json read
  std::string name, method, map, query;
  double boundary_m = 25;                          // Recall@N boundary
  std::array<double, 3> recall_at_1{};             // all, rpt, rev, in [0, 1]
  std::array<int64_t, 3> queries{};                // counted queries per category
  std::optional<double> recall_at_p95, recall_at_p99;  // all, at boundary_m, if computed
  std::optional<double> auc;                           // all, at boundary_m
  // Recall@1 misses answered with a pass of the masked category (miss_breakdown.h); unset
  // in files written before the breakdown existed.
  std::optional<std::array<int64_t, 3>> misses, answered_by_other_category;
};

// `path` is an evaluation folder or its metrics.json. Errors name the file and the field
// that is missing or of the wrong type.
absl::StatusOr<MetricsSummary> ReadMetricsSummary(const std::string& path);

// One row per run; with two or more runs a mean row. `baselines`, when not empty, pairs
// with `runs` in order: each pair must share its map and query foray (the error names
// both), and the table adds the baselines' rows, their mean and the mean of
// (run − baseline). Recall in percentage points.
absl::StatusOr<std::string> CompareTable(const std::vector<MetricsSummary>& runs,
                                         const std::vector<MetricsSummary>& baselines);

// For runs paired with baselines (as CompareTable checks them): a Markdown table of the
// exact McNemar test of Recall@1 per pair and category, from the misses.csv beside each
// metrics.json (paired_outcomes.h), and the test pooled over the pairs. Errors name a
// missing or malformed misses.csv, or a query that one of a pair counts and the other not.
absl::StatusOr<std::string> PairedRecallTable(const std::vector<MetricsSummary>& runs,
                                              const std::vector<MetricsSummary>& baselines);

}  // namespace radarplace::eval
