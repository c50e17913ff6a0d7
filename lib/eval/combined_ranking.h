// Two rankings of the same query and map forays as one: each method's distance matrix is
// divided by its own scale, the median over queries of a query's nearest distance, so
// that neither method's units dominate, and the two are mixed as
// (1 − weight) · first + weight · second. A pair either method did not score (a
// non-finite distance) stays unscored. Used to rank by two networks at once, e.g. one
// seeing fine detail and one seeing a wider field.
//
// Thread-compatible.
#pragma once

#include "absl/status/status.h"
#include "lib/eval/metrics.h"
#include "lib/eval/report.h"

namespace radarplace::eval {

// The median over queries of each query's nearest finite distance; 0 when no query has
// one.
double NearestDistanceScale(const std::vector<float>& distances, int64_t num_queries,
                            int64_t num_map);

// Mixes `second` into `first` (its distances rewritten, its evaluation redone with
// `options`, a note added). Errors, with `first` unchanged: the two are not on the same
// forays (named), `weight` outside [0, 1], or a method with no finite distance.
absl::Status CombineRankings(const MethodResult& second, double weight,
                             const EvalOptions& options, MethodResult* first);

}  // namespace radarplace::eval
