// SeqSLAM (Milford & Wyeth, ICRA 2012) over any query×map distance matrix: the
// sequence-matching baseline the filter is compared with.
//
// 1. Local contrast enhancement: each entry becomes (D_ij − μ) / σ with μ, σ the mean
//    and standard deviation of row i over map columns [j − contrast_window, j +
//    contrast_window], so a query that is far from everything stops looking far.
// 2. Trajectory search: for query i and map j, straight lines through (i, j) back over
//    the last `window` queries (online: the current scan and those before it) with
//    slope v map scans per query scan, v in [min_velocity, max_velocity] by
//    velocity_step, and −v too when `both_directions` (driving against the map). The
//    score of (i, j) is the smallest mean enhanced difference over those lines; lines
//    that leave the map do not count, and (i, j) with none inside it scores +inf.
// Non-finite entries (pairs a method never scored) count as the row's largest finite
// distance. Smaller scores are better, as for the input.
//
// Thread-safety: pure function; runs on `threads` workers over query rows.
#pragma once

#include <cstdint>
#include <vector>

#include "absl/status/status.h"

namespace radarplace::sequence {

struct SeqSlamOptions {
  int window = 16;
  int contrast_window = 10;
  double min_velocity = 0.4;
  double max_velocity = 2.0;
  double velocity_step = 0.1;
  bool both_directions = true;
  int threads = 2;
};

// out = nq × nm scores. Errors name the option out of range or a size mismatch.
absl::Status SeqSlamMatrix(const std::vector<float>& distances, int64_t num_queries,
                           int64_t num_map, const SeqSlamOptions& options,
                           std::vector<float>* out);

}  // namespace radarplace::sequence
