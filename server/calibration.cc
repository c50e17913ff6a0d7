#include "server/calibration.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "absl/strings/str_cat.h"
#include "lib/common/quantile.h"
#include "server/localizer.h"

namespace radarplace::server {

double MeanVariance(const std::vector<float>& variance) {
  return place::MeanVariance(variance.data(), static_cast<int64_t>(variance.size()));
}

absl::StatusOr<Calibration> CalibrateFromRun(const std::vector<place::Place>& places, int dim,
                                             const CalibrationOptions& options) {
  place::RouteIndex index(dim);
  if (absl::Status s = index.AddBatch(places); !s.ok()) return s;
  const int n = static_cast<int>(places.size());
  const int held_out = std::min(n, std::max(1, options.max_held_out));
  place::SearchOptions search;
  search.num_candidates = std::min(n, std::max(2, options.candidates));
  search.top_k = search.num_candidates;
  search.rerank = options.rank_by;

  std::vector<double> nearest_other;
  for (int k = 0; k < held_out; ++k) {
    const int i = static_cast<int>(static_cast<int64_t>(k) * n / held_out);
    const place::Place& p = places[i];
    auto found = index.Search(p.mean.data(), p.variance.data(), search);
    if (!found.ok()) return found.status();
    // The other places, in the localization order, as a query of this scan would meet
    // them with its own place and its temporal neighbours taken out.
    std::vector<ViewCandidate> others;
    for (const place::Candidate& c : *found) {
      if (c.place_id == i) continue;
      if (std::llabs(c.timestamp_us - p.timestamp_us) <= options.exclusion_us) continue;
      ViewCandidate other;
      other.candidate = c;
      others.push_back(other);
      // Only the shortlist is re-ranked; beyond it the first is the nearest.
      if (options.scan_context.candidates <= 0 || p.scan_context.empty() ||
          others.size() >= static_cast<size_t>(options.scan_context.candidates)) {
        break;
      }
    }
    if (others.empty()) continue;
    v1::ScanContextDescriptor descriptor;
    if (others.size() > 1 && descriptor.ParseFromString(p.scan_context)) {
      if (absl::Status s = RerankWithScanContext(index, descriptor, options.scan_context,
                                                 options.rank_by, &others);
          !s.ok()) {
        return s;
      }
    }
    nearest_other.push_back(others.front().candidate.kl);
  }
  if (nearest_other.size() < 3) {
    return absl::FailedPreconditionError(absl::StrCat(
        "header.calibrate: only ", nearest_other.size(), " of ", n,
        " places have another place more than ", options.exclusion_us / 1e6,
        " s away in time; send a longer run or explicit thresholds"));
  }
  std::vector<double> uncertainty;
  uncertainty.reserve(places.size());
  for (const place::Place& p : places) uncertainty.push_back(MeanVariance(p.variance));

  Calibration out;
  out.max_kl = InterpolatedQuantile(nearest_other, options.kl_quantile);
  out.max_uncertainty =
      InterpolatedQuantile(uncertainty, options.uncertainty_quantile) * options.uncertainty_margin;
  out.held_out = static_cast<int>(nearest_other.size());
  return out;
}

}  // namespace radarplace::server
