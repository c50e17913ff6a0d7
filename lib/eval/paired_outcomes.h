// Whether one method's Recall@1 differs from another's on the same queries by more than
// chance: the exact McNemar test on paired per-query outcomes.
//
// Two evaluations of one map and query foray score the same queries, so their
// Recall@1 outcomes pair query by query. Only the discordant queries carry evidence:
// b, those the run answers right and the baseline wrong, and c, the reverse. Under the
// hypothesis that neither method is better, each discordant query is b or c with
// probability one half, so the two-sided p-value is 2·P(X ≤ min(b, c)) for X ~
// Binomial(b + c, ½), at most 1. A difference of a few tenths of a point on a thousand
// queries is often a handful of discordant queries, which this makes plain.
//
// Queries of different worlds are independent, so the discordant counts of several
// pairs add up to one pooled test.
//
// Pure and thread-compatible; ReadQueryOutcomes reads one file.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <string>

#include "absl/status/statusor.h"
#include "lib/eval/miss_breakdown.h"

namespace radarplace::eval {

// One evaluation's counted queries per category (all, rpt, rev): query timestamp → its
// Recall@1 outcome (miss_breakdown.h).
using QueryHits = std::array<std::map<int64_t, RecallAtOneOutcome>, 3>;

// Reads an evaluation folder's misses.csv (report.h; `path` is the folder or the file).
// Errors name the file, the line and what was wrong.
absl::StatusOr<QueryHits> ReadQueryOutcomes(const std::string& path);

struct McNemar {
  int64_t paired = 0;        // queries counted by both
  int64_t run_only = 0;      // b: hit by the run, missed by the baseline
  int64_t baseline_only = 0; // c: the reverse
  // Of b and c, the misses answered with a true place of the masked category (a pass
  // driven the other way): a vehicle there is localised, only the rpt / rev split
  // counts a miss. In category all there are none.
  int64_t run_only_other_category = 0, baseline_only_other_category = 0;
  double p_value = 1;        // exact two-sided; 1 when there is no discordant query
};

// 2·P(X ≤ min(b, c)), X ~ Binomial(b + c, ½), at most 1.
double McNemarExactP(int64_t b, int64_t c);

// The test per category. Both must count the same queries (evaluations of one map and
// query at one boundary do); a query counted by one only is an error naming it.
absl::StatusOr<std::array<McNemar, 3>> PairOutcomes(const QueryHits& run,
                                                    const QueryHits& baseline);

// Discordant counts added over pairs, with the p-value of the sums.
McNemar Pool(const McNemar& a, const McNemar& b);

}  // namespace radarplace::eval
