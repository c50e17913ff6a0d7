// Recall@1 of a localized foray against its ground truth, split the paper's way into
// `rpt` (the vehicle drives the taught direction) and `rev` (it revisits the place at
// another heading, e.g. backwards), plus the acceptance rate.
//
// A query is correct when its best match's teach pose lies within `radius_m` of the
// query's ground-truth pose, whichever way that place was driven (a vehicle is where
// it is). With the map's poses (the teach foray) the categories partition the queries
// that have a map place within the radius: `rpt` when one of those places was driven
// the query's way (headings within 90°), `rev` when all of them were driven another
// way (the vehicle is on a road the teach run only drove backwards). So all = rpt +
// rev, and a vehicle that matches the place driven the other way on a road taught in
// both directions still counts as right. (Offline evaluation, `radarplace eval`, masks
// the other category's true places instead, as the paper does; its rpt and rev can
// overlap.) Without the map's poses, every query counts for `all` and a query is put
// in the category of its best match's heading (an approximation, flagged).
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
