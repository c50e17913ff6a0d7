#include "lib/eval/miss_breakdown.h"

#include <cmath>
#include <limits>

namespace radarplace::eval {
namespace {

double Planar(const radar::Pose2D& a, const radar::Pose2D& b) {
  return std::hypot(a.x - b.x, a.y - b.y);
}

// Nearer by distance, then by the lower map index: RecallAtN's order.
bool Closer(const float* row, int64_t a, int64_t b) {
  return row[a] != row[b] ? row[a] < row[b] : a < b;
}

}  // namespace

MissBreakdown BreakDownMisses(const MatrixInput& input, Category category,
                              const EvalOptions& options) {
  const int64_t nq = input.num_queries(), nm = input.num_map();
  const double b = options.recall_at_n_boundary_m;
  MissBreakdown out;
  out.category = category;
  out.boundary_m = b;
  for (int64_t i = 0; i < nq; ++i) {
    const radar::Pose2D& q = (*input.query_poses)[i];
    const float* row = input.distances + i * nm;
    int64_t nearest_any = -1, nearest_unmasked = -1;
    bool any_true = false;
    double nearest_true_m = std::numeric_limits<double>::infinity();
    for (int64_t j = 0; j < nm; ++j) {
      const radar::Pose2D& m = (*input.map_poses)[j];
      const PairLabel l = LabelPair(q, m, category, b, options.rpt_max_heading_deg);
      if (l == PairLabel::kTrue) {
        any_true = true;
        nearest_true_m = std::min(nearest_true_m, Planar(q, m));
      }
      if (!std::isfinite(row[j])) continue;
      if (nearest_any < 0 || Closer(row, j, nearest_any)) nearest_any = j;
      if (l != PairLabel::kMasked && (nearest_unmasked < 0 || Closer(row, j, nearest_unmasked))) {
        nearest_unmasked = j;
      }
    }
    if (!any_true) continue;
    ++out.queries;
    const auto label = [&](int64_t j, Category c) {
      return LabelPair(q, (*input.map_poses)[j], c, b, options.rpt_max_heading_deg);
    };
    if (nearest_unmasked >= 0 && label(nearest_unmasked, category) == PairLabel::kTrue) continue;
    ++out.misses;
    if (nearest_true_m > b / 2) ++out.at_truth_edge;
    if (nearest_any >= 0 && label(nearest_any, category) == PairLabel::kMasked) {
      ++out.answered_by_other_category;  // masked means true under kAll, of the other kind
    } else if (nearest_unmasked >= 0 &&
               Planar(q, (*input.map_poses)[nearest_unmasked]) <= 2 * b) {
      ++out.answer_near;
    } else {
      ++out.answer_far;
    }
  }
  return out;
}

}  // namespace radarplace::eval
