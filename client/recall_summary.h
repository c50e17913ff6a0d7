// Recall@1 of a localized foray against its ground truth, split the paper's way into
// `rpt` (the vehicle drives the taught direction) and `rev` (it revisits the place at
// another heading, e.g. backwards), plus the acceptance rate.
//
// A query is correct when its best match's teach pose lies within `radius_m` of the
// query's ground-truth pose. Category: a map place is `rpt` for a query when their
// headings differ by less than 90°, `rev` otherwise.
// With the map's poses (the teach foray), the denominators are exact: a query counts
// for a category when some map place of that category lies within the radius, and a
// correct match of the other category does not count for it (the other category's
// true positives are masked). Without them, every query counts for `all` and a query
// is put in the category of its best match's heading (an approximation, flagged).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "lib/radar/ground_truth.h"

namespace radarplace::client {

struct QueryOutcome {
  radar::Pose2D query;                    // ground truth of the query scan
  std::optional<radar::Pose2D> best;      // teach pose of the best candidate, if any
  bool accepted = false;
};

struct RecallCounts {
  uint64_t eligible = 0;
  uint64_t correct = 0;
  double recall() const { return eligible ? static_cast<double>(correct) / eligible : 0.0; }
};

struct RecallSummary {
  RecallCounts all, rpt, rev;
  uint64_t queries = 0;
  uint64_t accepted = 0;
  uint64_t accepted_correct = 0;      // accepted and correct (precision of acceptance)
  bool exact_denominators = false;    // map poses were given
  double acceptance_rate() const { return queries ? static_cast<double>(accepted) / queries : 0; }
};

inline constexpr double kRecallRadiusM = 25.0;

bool SameHeading(const radar::Pose2D& a, const radar::Pose2D& b);

// `map` may be empty (approximate split, see above).
RecallSummary SummarizeRecall(const std::vector<QueryOutcome>& outcomes,
                              const std::vector<radar::Pose2D>& map,
                              double radius_m = kRecallRadiusM);

// "Recall@1 (25 m): all 0.912 (519/569)  rpt ...  rev ...  accepted 87.0 %" (the
// acceptance part only when `with_acceptance`).
std::string FormatRecall(const RecallSummary& summary, bool with_acceptance = true);

}  // namespace radarplace::client
