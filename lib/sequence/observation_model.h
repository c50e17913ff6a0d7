// How much one scan's distance to a place says about the vehicle being there,
// calibrated per route from its own teach runs (no per-world constants).
//
// Distances are made scale-free per scan: x = ln(d / d_ref), with d_ref the median of
// the scan's distances to a fixed set of reference places spread along the route. A
// scan in poor conditions (all distances larger) or a different ranking (KL in nats or
// cosine in [0, 2]) moves d and d_ref together, so x is comparable across scans.
//
// Calibration: teach places serve as queries against their own route. A place a few
// metres away (`near_min_m`..`near_max_m`, not the scan itself: a later vehicle is never
// in exactly the same spot) is a positive; a place farther than `far_min_m` is a
// negative. With both classes weighing the same, P(positive | x) is the likelihood
// ratio's odds: log p(x | here) / p(x | elsewhere) = logit P(positive | x). It is
// estimated by isotonic regression (non-increasing in x, pooled into blocks of at least
// 1/40 of the samples, interpolated between them): real distance distributions are
// far from logistic (a far place's x has a long tail of chance look-alikes, a near
// place almost never looks typical), and most of a sequence's evidence is the strong
// "not here" of a typical distance. A balanced logistic fit α + β·x is kept as the
// test of whether the distances carry place information at all. Two guards make the
// ratio robust: a share `miss_share` of scans at the right place is taken to look like
// any other place (occlusion, traffic, a lane or heading the teach run never saw), so
// p(x | here) = (1 − ε)·p_near(x) + ε·p_far(x) and the ratio never drops below ε; and
// the ratio is clamped at e^max_log_ratio, so that one aliased scan cannot outvote a
// sequence.
//
// Thread-safety: an ObservationModel is an immutable value; CalibrateObservation is a
// pure function of its inputs (the scorer is called from the calling thread only).
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "lib/sequence/route_track.h"

namespace radarplace::sequence {

struct ObservationOptions {
  int anchors = 400;          // teach places used as queries (evenly spaced)
  int per_anchor = 8;         // positives and negatives taken per anchor, each
  double near_min_m = 2.0;    // positives: places this far from the anchor…
  double near_max_m = 10.0;   // …up to this far
  double far_min_m = 50.0;    // negatives: places farther than this
  int reference_places = 48;  // evenly spaced places giving each scan's d_ref
  double max_log_ratio = 8.0;
  double miss_share = 0.1;
};

struct ObservationModel {
  double alpha = 0;  // logistic summary: log-odds at x = 0 (a distance equal to d_ref)
  double beta = 0;   // logistic summary: log-odds per unit of x; negative = informative
  std::vector<float> knot_x, knot_log_ratio;  // the isotonic ratio (ascending x)
  double max_log_ratio = 8.0;
  double miss_share = 0.1;
  std::vector<int64_t> references;  // place indices, ascending
  int positives = 0, negatives = 0;  // calibration samples used

  // log p(d | at `place`) / p(d | elsewhere), in [ln miss_share, max_log_ratio]; 0 (no
  // evidence) when d or reference is not finite or the reference is not positive.
  double LogRatio(double distance, double reference) const;
  // The median of the finite entries (0 when none): a scan's d_ref from its distances
  // to `references`.
  static double Reference(std::vector<float> distances);
};

// Distances of teach place `anchor`, used as a query, to `places` (same order).
using TeachScorer = std::function<absl::Status(int64_t anchor, const std::vector<int64_t>& places,
                                               std::vector<float>* out)>;

// FAILED_PRECONDITION when the route yields fewer than 20 positives or negatives (too
// short, or no poses), or when near places are not closer than far ones (β ≥ 0: the
// distances carry no place information); INVALID_ARGUMENT for options out of range.
absl::StatusOr<ObservationModel> CalibrateObservation(const RouteTrack& track,
                                                      const TeachScorer& scorer,
                                                      const ObservationOptions& options = {});

}  // namespace radarplace::sequence
