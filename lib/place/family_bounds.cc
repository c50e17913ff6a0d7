#include "lib/place/family_bounds.h"

#include <cmath>

#include "absl/strings/str_cat.h"

namespace radarplace::place {

absl::Status CheckFamily(const float* mean, const float* variance, int dim,
                         const std::string& what) {
  double nn = 0;
  for (int k = 0; k < dim; ++k) {
    if (!std::isfinite(mean[k]) || std::fabs(mean[k]) > kMaxMeanNorm) {
      return absl::InvalidArgumentError(absl::StrCat(
          what, "mean[", k, "]: expected a finite value in [-", kMaxMeanNorm, ", ", kMaxMeanNorm,
          "] (a mean of unit vectors), got ", mean[k]));
    }
    nn += double(mean[k]) * mean[k];
    if (variance != nullptr && !(variance[k] >= 0 && variance[k] <= kMaxVariance)) {
      return absl::InvalidArgumentError(absl::StrCat(what, "variance[", k,
                                                     "]: expected a finite value in [0, ",
                                                     kMaxVariance, "], got ", variance[k]));
    }
  }
  if (nn == 0) return absl::InvalidArgumentError(absl::StrCat(what, "mean: all zero"));
  const double norm = std::sqrt(nn);
  if (!(norm >= kMinMeanNorm && norm <= kMaxMeanNorm)) {
    return absl::InvalidArgumentError(absl::StrCat(
        what, "mean: expected an L2 norm in [", kMinMeanNorm, ", ", kMaxMeanNorm,
        "] (the mean of unit-length embeddings), got ", norm));
  }
  return absl::OkStatus();
}

}  // namespace radarplace::place
