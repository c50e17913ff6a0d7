// What a valid MC-dropout family looks like, checked wherever one enters the system
// (uploads, queries, a route read from disk). A family's mean is the mean of T
// L2-normalised embeddings, so its norm is at most 1; each variance is that of values in
// [-1, 1], so it is at most 1 (T/(T-1) ≤ 2 with Bessel's correction). Bounding both keeps
// every KL and cosine distance the index computes finite: with variances floored at
// 1e-6, one dimension adds at most (2 + 4) / 1e-6 to the divergence.
// Torch-free.
#pragma once

#include <string>

#include "absl/status/status.h"

namespace radarplace::place {

inline constexpr double kMaxMeanNorm = 1.001;  // ‖μ‖ ≤ 1 up to float rounding
inline constexpr double kMinMeanNorm = 1e-3;   // below it the direction is noise
inline constexpr float kMaxVariance = 2.0f;

// OK, or INVALID_ARGUMENT "<what>mean: ..." / "<what>variance[k]: ..." naming the first
// offending value. `variance` may be null (a mean alone). `what` prefixes the field names.
absl::Status CheckFamily(const float* mean, const float* variance, int dim,
                         const std::string& what);

}  // namespace radarplace::place
