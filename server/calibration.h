// Acceptance thresholds calibrated from a teach run (see docs/services.md).
//
// max_kl: every place of the run is held out in turn and searched against the run's
// other places, ignoring those within `exclusion_us` of it in time (its temporal
// neighbours show the same place). The KL to the best remaining place is how close two
// DIFFERENT places of this route look; max_kl is the `kl_quantile` quantile of those
// values, so a match is accepted only when it is closer than (1 − q) of distinct-place
// pairs are.
// With Scan Context re-ranking on (as localization has it), the best remaining place is
// the first of the re-ranked non-neighbours, since that is the candidate acceptance
// judges: a re-ranked first place can have a larger KL than the KL-nearest one.
// max_uncertainty: the `uncertainty_quantile` quantile of the places' mean variance,
// times `uncertainty_margin`: a query more spread out than nearly every teach scan is
// not trusted.
//
// Thread-safe (pure function).
#pragma once

#include <cstdint>
#include <vector>

#include "absl/status/statusor.h"
#include "lib/place/route_index.h"
#include "server/scan_context_descriptor.h"

namespace radarplace::server {

struct CalibrationOptions {
  int64_t exclusion_us = 10'000'000;
  double kl_quantile = 0.05;
  double uncertainty_quantile = 0.99;
  double uncertainty_margin = 1.5;
  int max_held_out = 1000;  // evenly spaced places held out, bounding the cost
  int candidates = 256;     // FAISS candidates per held-out place
  // The order localization uses; the nearest other place is the first of this order.
  place::Rerank rank_by = place::Rerank::kKl;
  // The re-ranking localization applies after that order (off by default); places
  // without a descriptor are held out unre-ranked.
  ScanContextRerank scan_context;
};

struct Calibration {
  double max_kl = 0;
  double max_uncertainty = 0;
  int held_out = 0;  // places that had a non-neighbour to compare with
};

// Mean of a family's per-dimension variances (the query_uncertainty of the API).
double MeanVariance(const std::vector<float>& variance);

// FAILED_PRECONDITION when fewer than 3 places have a place outside their exclusion
// window (a run too short to calibrate from).
absl::StatusOr<Calibration> CalibrateFromRun(const std::vector<place::Place>& places, int dim,
                                             const CalibrationOptions& options);

}  // namespace radarplace::server
