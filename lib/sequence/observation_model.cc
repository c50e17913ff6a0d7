#include "lib/sequence/observation_model.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "absl/strings/str_cat.h"

namespace radarplace::sequence {
namespace {

// Scale-free distance; a small offset keeps a zero distance (a scan against itself)
// finite.
double LogRatioOf(double d, double ref) { return std::log((d + 1e-6 * ref) / ref); }

// Weighted 1-D logistic regression by Newton's method: log-odds = a + b·x.
void FitLogistic(const std::vector<double>& x, const std::vector<int>& y,
                 const std::vector<double>& w, double* a, double* b) {
  *a = 0;
  *b = 0;
  for (int iter = 0; iter < 100; ++iter) {
    double ga = 0, gb = 0, haa = 0, hab = 0, hbb = 1e-6;  // tiny ridge: separable data
    gb -= 1e-6 * *b;
    for (size_t i = 0; i < x.size(); ++i) {
      const double z = *a + *b * x[i];
      const double p = 1.0 / (1.0 + std::exp(-z));
      const double r = w[i] * (y[i] - p);
      ga += r;
      gb += r * x[i];
      const double h = w[i] * p * (1 - p);
      haa += h;
      hab += h * x[i];
      hbb += h * x[i] * x[i];
    }
    const double det = haa * hbb - hab * hab;
    if (!(std::abs(det) > 1e-300)) break;
    const double da = (hbb * ga - hab * gb) / det, db = (haa * gb - hab * ga) / det;
    *a += da;
    *b += db;
    if (std::abs(da) + std::abs(db) < 1e-10) break;
  }
}

// Isotonic regression of y on x, non-increasing, by pooling adjacent violators; blocks
// are then pooled until each holds `min_weight`. Knots: each block's mean x and the
// logit of its (clamped) mean y.
void FitIsotonic(const std::vector<double>& x, const std::vector<int>& y,
                 const std::vector<double>& w, double min_weight, std::vector<float>* knot_x,
                 std::vector<float>* knot_lr) {
  std::vector<size_t> order(x.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return x[a] != x[b] ? x[a] < x[b] : a < b; });
  struct Block {
    double wy, w, wx;
  };
  std::vector<Block> blocks;
  for (size_t i : order) {
    blocks.push_back({w[i] * y[i], w[i], w[i] * x[i]});
    while (blocks.size() > 1) {
      const Block& b = blocks.back();
      const Block& a = blocks[blocks.size() - 2];
      if (b.wy / b.w <= a.wy / a.w) break;  // non-increasing holds
      Block m{a.wy + b.wy, a.w + b.w, a.wx + b.wx};
      blocks.pop_back();
      blocks.back() = m;
    }
  }
  std::vector<Block> pooled;
  for (const Block& b : blocks) {
    if (!pooled.empty() && pooled.back().w < min_weight) {
      pooled.back() = {pooled.back().wy + b.wy, pooled.back().w + b.w, pooled.back().wx + b.wx};
    } else {
      pooled.push_back(b);
    }
  }
  if (pooled.size() > 1 && pooled.back().w < min_weight) {
    const Block b = pooled.back();
    pooled.pop_back();
    pooled.back() = {pooled.back().wy + b.wy, pooled.back().w + b.w, pooled.back().wx + b.wx};
  }
  knot_x->clear();
  knot_lr->clear();
  for (const Block& b : pooled) {
    const double p = std::clamp(b.wy / b.w, 0.005, 0.995);
    knot_x->push_back(static_cast<float>(b.wx / b.w));
    knot_lr->push_back(static_cast<float>(std::log(p / (1 - p))));
  }
}

}  // namespace

double ObservationModel::LogRatio(double distance, double reference) const {
  if (!std::isfinite(distance) || !std::isfinite(reference) || !(reference > 0)) return 0.0;
  const double x = LogRatioOf(std::max(0.0, distance), reference);
  double v = alpha + beta * x;
  if (!knot_x.empty()) {
    auto it = std::upper_bound(knot_x.begin(), knot_x.end(), static_cast<float>(x));
    if (it == knot_x.begin()) {
      v = knot_log_ratio.front();
    } else if (it == knot_x.end()) {
      v = knot_log_ratio.back();
    } else {
      const size_t k = it - knot_x.begin();
      const double t = (x - knot_x[k - 1]) / (knot_x[k] - knot_x[k - 1]);
      v = knot_log_ratio[k - 1] + t * (knot_log_ratio[k] - knot_log_ratio[k - 1]);
    }
  }
  v = std::min(v, max_log_ratio);
  return std::log((1 - miss_share) * std::exp(v) + miss_share);
}

double ObservationModel::Reference(std::vector<float> distances) {
  distances.erase(std::remove_if(distances.begin(), distances.end(),
                                 [](float d) { return !std::isfinite(d); }),
                  distances.end());
  if (distances.empty()) return 0.0;
  const size_t mid = distances.size() / 2;
  std::nth_element(distances.begin(), distances.begin() + mid, distances.end());
  double hi = distances[mid];
  if (distances.size() % 2 == 1) return hi;
  const double lo = *std::max_element(distances.begin(), distances.begin() + mid);
  return 0.5 * (lo + hi);
}

absl::StatusOr<ObservationModel> CalibrateObservation(const RouteTrack& track,
                                                      const TeachScorer& scorer,
                                                      const ObservationOptions& o) {
  if (o.anchors < 1 || o.per_anchor < 1 || o.reference_places < 1) {
    return absl::InvalidArgumentError(absl::StrCat(
        "observation: anchors, per_anchor and reference_places must be >= 1, got ", o.anchors,
        ", ", o.per_anchor, ", ", o.reference_places));
  }
  if (!(o.near_min_m >= 0 && o.near_max_m > o.near_min_m && o.far_min_m > o.near_max_m)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "observation: expected 0 <= near_min_m < near_max_m < far_min_m, got ", o.near_min_m,
        ", ", o.near_max_m, ", ", o.far_min_m));
  }
  if (!(o.max_log_ratio > 0)) {
    return absl::InvalidArgumentError(
        absl::StrCat("observation.max_log_ratio: expected > 0, got ", o.max_log_ratio));
  }
  if (!(o.miss_share > 0 && o.miss_share < 1)) {
    return absl::InvalidArgumentError(
        absl::StrCat("observation.miss_share: expected a value in (0, 1), got ", o.miss_share));
  }
  const int64_t n = track.num_places();
  ObservationModel model;
  model.max_log_ratio = o.max_log_ratio;
  model.miss_share = o.miss_share;
  const int64_t num_refs = std::min<int64_t>(n, o.reference_places);
  for (int64_t k = 0; k < num_refs; ++k) model.references.push_back(k * n / num_refs);

  auto position = [&](int64_t place) -> const RouteTrack::Cell& {
    return track.cell(track.cell_of_place(place));
  };
  std::vector<double> xs;
  std::vector<int> ys;
  const int64_t num_anchors = std::min<int64_t>(n, o.anchors);
  std::vector<float> dist;
  for (int64_t k = 0; k < num_anchors; ++k) {
    const int64_t a = k * n / num_anchors;
    const RouteTrack::Cell& at = position(a);
    std::vector<int64_t> near, far;
    for (int64_t c : track.CellsNear(at.x, at.y, o.near_max_m)) {
      if (std::hypot(track.cell(c).x - at.x, track.cell(c).y - at.y) < o.near_min_m) continue;
      for (int64_t p : track.places_in_cell(c)) {
        if (p != a) near.push_back(p);
      }
    }
    if (near.empty()) continue;
    // Evenly spaced picks, deterministic.
    std::vector<int64_t> picks;
    for (int j = 0; j < o.per_anchor && j < static_cast<int>(near.size()); ++j) {
      picks.push_back(near[j * near.size() / std::min<size_t>(near.size(), o.per_anchor)]);
    }
    const size_t num_near = picks.size();
    // Far places: walk the route with a stride from an anchor-dependent offset.
    const int64_t stride = std::max<int64_t>(1, n / (4 * o.per_anchor));
    for (int64_t j = 0, p = (a * 7919 + 13) % n; j < n && far.size() < num_near;
         ++j, p = (p + stride) % n) {
      const RouteTrack::Cell& c = position(p);
      if (std::hypot(c.x - at.x, c.y - at.y) > o.far_min_m) far.push_back(p);
    }
    if (far.empty()) continue;
    picks.insert(picks.end(), far.begin(), far.end());
    std::vector<int64_t> asked = picks;
    asked.insert(asked.end(), model.references.begin(), model.references.end());
    if (absl::Status s = scorer(a, asked, &dist); !s.ok()) return s;
    if (dist.size() != asked.size()) {
      return absl::InternalError(absl::StrCat("observation: scorer returned ", dist.size(),
                                              " distances for ", asked.size(), " places"));
    }
    std::vector<float> refs;
    for (size_t j = picks.size(); j < asked.size(); ++j) {
      if (asked[j] != a) refs.push_back(dist[j]);
    }
    const double ref = ObservationModel::Reference(refs);
    if (!(ref > 0)) continue;
    for (size_t j = 0; j < picks.size(); ++j) {
      if (!std::isfinite(dist[j])) continue;
      xs.push_back(LogRatioOf(std::max(0.0f, dist[j]), ref));
      ys.push_back(j < num_near ? 1 : 0);
    }
  }
  for (int y : ys) (y ? model.positives : model.negatives)++;
  if (model.positives < 20 || model.negatives < 20) {
    return absl::FailedPreconditionError(absl::StrCat(
        "observation calibration: ", model.positives, " near and ", model.negatives,
        " far teach pairs (need 20 each); the route is too short or has no poses"));
  }
  std::vector<double> w(xs.size());
  for (size_t i = 0; i < xs.size(); ++i) {
    w[i] = ys[i] ? 0.5 / model.positives : 0.5 / model.negatives;
  }
  FitLogistic(xs, ys, w, &model.alpha, &model.beta);
  FitIsotonic(xs, ys, w, 1.0 / 40, &model.knot_x, &model.knot_log_ratio);
  if (!(model.beta < 0) || !std::isfinite(model.alpha)) {
    return absl::FailedPreconditionError(absl::StrCat(
        "observation calibration: near places are not closer than far ones (slope ",
        model.beta, "); the distances carry no place information"));
  }
  return model;
}

}  // namespace radarplace::sequence
