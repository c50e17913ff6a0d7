// Why queries miss at Recall@1: a breakdown that says whether a category's shortfall is
// confusion between places or an effect of the category split itself.
//
// The rpt/rev decomposition (metrics.h) masks the other category's true pairs. A query
// counted in rpt can therefore lie within the boundary of a map pass driven the other
// way, be answered with that pass (a correct localisation for a vehicle), and still miss
// in rpt, because the masked answer is skipped and the next one is elsewhere. The
// breakdown counts such misses apart, and says how far the remaining wrong answers are.
//
// Pure and thread-compatible.
#pragma once

#include <cstdint>
#include <limits>
#include <vector>

#include "lib/eval/metrics.h"

namespace radarplace::eval {

enum class RecallAtOneOutcome : uint8_t {
  kNotCounted,  // no unmasked true map scan: not one of the category's queries
  kHit,         // the nearest unmasked map scan is a true one
  // The misses, each exactly one of these, tested in this order:
  kAnsweredByOtherCategory,  // the nearest map scan overall is a true pair the category
                             // masks (a pass of the other kind)
  kAnswerNear,               // the unmasked answer lies within twice the boundary
  kAnswerFar,                // farther, or no unmasked map scan was scored (and the nearest
                             // scored one, if any, is not a masked true place)
};
// "not_counted", "hit", "other_category", "near", "far".
const char* OutcomeName(RecallAtOneOutcome o);
inline bool IsMiss(RecallAtOneOutcome o) {
  return o != RecallAtOneOutcome::kNotCounted && o != RecallAtOneOutcome::kHit;
}

struct QueryOutcome {
  RecallAtOneOutcome outcome = RecallAtOneOutcome::kNotCounted;
  int64_t answer = -1;  // the nearest unmasked map scan; -1 when none was scored
  double answer_error_m = std::numeric_limits<double>::infinity();  // query to answer
  double nearest_truth_m = std::numeric_limits<double>::infinity();  // to its nearest true
                                                                      // scan of the category
};

// Every query's outcome at the Recall@N boundary; ties are broken by map index, as
// RecallAtN breaks them.
std::vector<QueryOutcome> ClassifyRecallAtOne(const MatrixInput& input, Category category,
                                              const EvalOptions& options);

struct MissBreakdown {
  Category category = Category::kAll;
  double boundary_m = 25.0;  // EvalOptions::recall_at_n_boundary_m
  int64_t queries = 0;       // as RecallAtNResult::num_queries
  int64_t misses = 0;        // queries whose nearest unmasked map scan is not a true one
  int64_t answered_by_other_category = 0;  // misses by kind (RecallAtOneOutcome)
  int64_t answer_near = 0;
  int64_t answer_far = 0;
  // Of all misses: the query's nearest true map scan of this category is farther than
  // half the boundary, i.e. the query is at the edge of the category's ground truth.
  int64_t at_truth_edge = 0;
};

// The counts of ClassifyRecallAtOne's outcomes: from the matrix, or from outcomes it
// already gave for `category` at `boundary_m`.
MissBreakdown BreakDownMisses(const MatrixInput& input, Category category,
                              const EvalOptions& options);
MissBreakdown BreakDownMisses(const std::vector<QueryOutcome>& outcomes, Category category,
                              double boundary_m);

}  // namespace radarplace::eval
