#include "lib/eval/miss_breakdown.h"

#include <algorithm>
#include <cmath>

#include "lib/radar/ground_truth.h"

namespace radarplace::eval {
namespace {

// Nearer by distance, then by the lower map index: RecallAtN's order.
bool Closer(const float* row, int64_t a, int64_t b) {
  return row[a] != row[b] ? row[a] < row[b] : a < b;
}

}  // namespace

const char* OutcomeName(RecallAtOneOutcome o) {
  switch (o) {
    case RecallAtOneOutcome::kNotCounted: return "not_counted";
    case RecallAtOneOutcome::kHit: return "hit";
    case RecallAtOneOutcome::kAnsweredByOtherCategory: return "other_category";
    case RecallAtOneOutcome::kAnswerNear: return "near";
    case RecallAtOneOutcome::kAnswerFar: return "far";
  }
  return "unknown";
}

std::vector<QueryOutcome> ClassifyRecallAtOne(const MatrixInput& input, Category category,
                                              const EvalOptions& options) {
  const int64_t nq = input.num_queries(), nm = input.num_map();
  const double b = options.recall_at_n_boundary_m;
  std::vector<QueryOutcome> out(nq);
  for (int64_t i = 0; i < nq; ++i) {
    const radar::Pose2D& q = (*input.query_poses)[i];
    const float* row = input.distances + i * nm;
    const auto label = [&](int64_t j) {
      return LabelPair(q, (*input.map_poses)[j], category, b, options.rpt_max_heading_deg);
    };
    QueryOutcome& o = out[i];
    int64_t nearest_any = -1;
    for (int64_t j = 0; j < nm; ++j) {
      const PairLabel l = label(j);
      if (l == PairLabel::kTrue) {
        o.nearest_truth_m =
            std::min(o.nearest_truth_m, radar::PlanarDistance(q, (*input.map_poses)[j]));
      }
      if (!std::isfinite(row[j])) continue;
      if (nearest_any < 0 || Closer(row, j, nearest_any)) nearest_any = j;
      if (l != PairLabel::kMasked && (o.answer < 0 || Closer(row, j, o.answer))) o.answer = j;
    }
    if (!std::isfinite(o.nearest_truth_m)) continue;  // kNotCounted
    if (o.answer >= 0) o.answer_error_m = radar::PlanarDistance(q, (*input.map_poses)[o.answer]);
    if (o.answer >= 0 && label(o.answer) == PairLabel::kTrue) {
      o.outcome = RecallAtOneOutcome::kHit;
    } else if (nearest_any >= 0 && label(nearest_any) == PairLabel::kMasked) {
      // Masked means true once nothing is masked: a true place of the other kind.
      o.outcome = RecallAtOneOutcome::kAnsweredByOtherCategory;
    } else if (o.answer_error_m <= 2 * b) {
      o.outcome = RecallAtOneOutcome::kAnswerNear;
    } else {
      o.outcome = RecallAtOneOutcome::kAnswerFar;
    }
  }
  return out;
}

MissBreakdown BreakDownMisses(const MatrixInput& input, Category category,
                              const EvalOptions& options) {
  return BreakDownMisses(ClassifyRecallAtOne(input, category, options), category,
                         options.recall_at_n_boundary_m);
}

MissBreakdown BreakDownMisses(const std::vector<QueryOutcome>& outcomes, Category category,
                              double boundary_m) {
  MissBreakdown out;
  out.category = category;
  out.boundary_m = boundary_m;
  for (const QueryOutcome& o : outcomes) {
    if (o.outcome == RecallAtOneOutcome::kNotCounted) continue;
    ++out.queries;
    if (!IsMiss(o.outcome)) continue;
    ++out.misses;
    if (o.nearest_truth_m > out.boundary_m / 2) ++out.at_truth_edge;
    switch (o.outcome) {
      case RecallAtOneOutcome::kAnsweredByOtherCategory: ++out.answered_by_other_category; break;
      case RecallAtOneOutcome::kAnswerNear: ++out.answer_near; break;
      default: ++out.answer_far; break;
    }
  }
  return out;
}

}  // namespace radarplace::eval
