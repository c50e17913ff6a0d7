#include "lib/sequence/sequence_filter.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <unordered_map>
#include <unordered_set>

#include "absl/strings/str_cat.h"
#include "lib/sequence/merge_by_state.h"

namespace radarplace::sequence {
namespace {

constexpr double kTwoPi = 2 * M_PI;

absl::Status CheckPositive(double v, const char* field, bool allow_zero = false) {
  if (std::isfinite(v) && (allow_zero ? v >= 0 : v > 0)) return absl::OkStatus();
  return absl::InvalidArgumentError(
      absl::StrCat(field, ": expected a finite value ", allow_zero ? ">= 0" : "> 0", ", got ", v));
}

absl::Status CheckShare(double v, const char* field) {
  if (v >= 0 && v <= 1) return absl::OkStatus();
  return absl::InvalidArgumentError(absl::StrCat(field, ": expected a value in [0, 1], got ", v));
}

}  // namespace

const char* DirectionName(Direction d) { return d == Direction::kWith ? "with" : "against"; }

const char* TrackStateName(TrackState s) {
  switch (s) {
    case TrackState::kTracking: return "tracking";
    case TrackState::kLost: return "lost";
    case TrackState::kOffRoute: return "off_route";
  }
  return "?";
}

SequenceFilter::SequenceFilter(std::shared_ptr<const RouteTrack> track, ObservationModel model,
                               std::string route_id, const FilterOptions& options)
    : track_(std::move(track)),
      model_(std::move(model)),
      route_id_(std::move(route_id)),
      options_(options) {
  Reset();
}

absl::StatusOr<SequenceFilter> SequenceFilter::Create(std::shared_ptr<const RouteTrack> track,
                                                      ObservationModel model,
                                                      std::string route_id,
                                                      const FilterOptions& o) {
  if (track == nullptr) return absl::InvalidArgumentError("track: null");
  if (route_id.empty()) return absl::InvalidArgumentError("route_id: empty");
  for (const absl::Status& s :
       {CheckPositive(o.min_speed_mps, "min_speed_mps", true),
        CheckPositive(o.max_speed_mps, "max_speed_mps"),
        CheckShare(o.tracked_speed_share, "tracked_speed_share"),
        CheckPositive(o.speed_window_s, "speed_window_s"),
        CheckShare(o.speed_margin, "speed_margin"),
        CheckPositive(o.odometry_sigma_m, "odometry_sigma_m"),
        CheckPositive(o.odometry_sigma_share, "odometry_sigma_share", true),
        CheckPositive(o.max_odometry_speed_mps, "max_odometry_speed_mps"),
        CheckPositive(o.estimated_odometry_sigma_m, "estimated_odometry_sigma_m"),
        CheckPositive(o.estimated_odometry_sigma_share, "estimated_odometry_sigma_share", true),
        CheckShare(o.estimated_odometry_share, "estimated_odometry_share"),
        CheckPositive(o.position_sigma_m, "position_sigma_m"),
        CheckPositive(o.yaw_sigma_rad, "yaw_sigma_rad"),
        CheckShare(o.yaw_outlier_share, "yaw_outlier_share"),
        CheckPositive(o.yaw_outlier_range_rad, "yaw_outlier_range_rad"),
        CheckShare(o.junction_share, "junction_share"),
        CheckPositive(o.flip_rate_hz, "flip_rate_hz", true),
        CheckPositive(o.leave_rate_hz, "leave_rate_hz", true),
        CheckPositive(o.return_rate_hz, "return_rate_hz", true),
        CheckPositive(o.kidnap_rate_hz, "kidnap_rate_hz", true),
        CheckShare(o.off_route_prior, "off_route_prior"),
        CheckPositive(o.evidence_weight, "evidence_weight"),
        CheckPositive(o.turn_rate_rad_s, "turn_rate_rad_s", true),
        CheckPositive(o.prune_mass, "prune_mass", true),
        CheckPositive(o.confidence_radius_m, "confidence_radius_m"),
        CheckShare(o.tracking_confidence, "tracking_confidence"),
        CheckPositive(o.reset_after_s, "reset_after_s")}) {
    if (!s.ok()) return s;
  }
  if (o.max_speed_mps < o.min_speed_mps) {
    return absl::InvalidArgumentError(absl::StrCat("max_speed_mps: expected >= min_speed_mps ",
                                                   o.min_speed_mps, ", got ", o.max_speed_mps));
  }
  if (o.global_candidates < 1 || o.global_every < 1 || o.max_scored_cells < 1 ||
      o.max_hypotheses < 1) {
    return absl::InvalidArgumentError(absl::StrCat(
        "global_candidates, global_every, max_scored_cells, max_hypotheses: expected >= 1, got ",
        o.global_candidates, ", ", o.global_every, ", ", o.max_scored_cells, ", ",
        o.max_hypotheses));
  }
  for (int64_t r : model.references) {
    if (r < 0 || r >= track->num_places()) {
      return absl::InvalidArgumentError(absl::StrCat("model.references: place ", r,
                                                     " outside the route's ", track->num_places(),
                                                     " places"));
    }
  }
  return SequenceFilter(std::move(track), std::move(model), std::move(route_id), o);
}

void SequenceFilter::Reset() {
  belief_ = Prior();
  started_ = false;
  last_timestamp_us_ = 0;
  sequence_ = 0;
  scans_since_global_ = 0;
  search_next_ = false;
  tracking_ = false;
  speed_track_.clear();
}

SequenceFilter::Belief SequenceFilter::Prior() const {
  Belief b;
  b.off_route = options_.off_route_prior;
  b.background = 1.0 - options_.off_route_prior;
  return b;
}

absl::Status SequenceFilter::Validate(const ScanInput& scan) const {
  if (scan.route_id != route_id_) {
    return absl::FailedPreconditionError(absl::StrCat("route_id: this filter follows route \"",
                                                      route_id_, "\", got \"", scan.route_id,
                                                      "\" (a new route needs a new filter)"));
  }
  if (started_ && scan.timestamp_us <= last_timestamp_us_) {
    return absl::InvalidArgumentError(absl::StrCat("timestamp_us: expected > the previous scan's ",
                                                   last_timestamp_us_, ", got ",
                                                   scan.timestamp_us));
  }
  if (scan.odometry_m) {
    const double d = *scan.odometry_m;
    if (!std::isfinite(d) || d < 0) {
      return absl::InvalidArgumentError(
          absl::StrCat("odometry_m: expected a finite distance >= 0, got ", d));
    }
    if (started_) {
      const double dt = 1e-6 * static_cast<double>(scan.timestamp_us - last_timestamp_us_);
      if (d > options_.max_odometry_speed_mps * dt) {
        return absl::InvalidArgumentError(absl::StrCat(
            "odometry_m: expected at most ", options_.max_odometry_speed_mps * dt, " m in ", dt,
            " s (max_odometry_speed_mps ", options_.max_odometry_speed_mps, "), got ", d));
      }
    }
  }
  if (scan.yaw_change_rad) {
    const double y = *scan.yaw_change_rad;
    if (!std::isfinite(y) || std::abs(y) > kTwoPi) {
      return absl::InvalidArgumentError(
          absl::StrCat("yaw_change_rad: expected a finite angle in [-2π, 2π], got ", y));
    }
  }
  return absl::OkStatus();
}

absl::StatusOr<Estimate> SequenceFilter::Step(const ScanInput& input, PlaceScorer& scorer) {
  // Estimated odometry is the server's own guess, not the vehicle's input: one beyond
  // the speed range (a registration that locked onto the wrong structure) or with a
  // yaw change beyond a turn per scan is dropped, and the scan moves by its timestamp.
  ScanInput scan = input;
  bool dropped = false;
  if (scan.odometry_estimated && scan.odometry_m && started_) {
    const double dt = 1e-6 * static_cast<double>(scan.timestamp_us - last_timestamp_us_);
    const bool plausible =
        std::isfinite(*scan.odometry_m) && *scan.odometry_m >= 0 &&
        *scan.odometry_m <= options_.max_speed_mps * std::max(dt, 0.0) &&
        (!scan.yaw_change_rad || (std::isfinite(*scan.yaw_change_rad) &&
                                  std::abs(*scan.yaw_change_rad) <= M_PI));
    if (!plausible) {
      dropped = true;
      scan.odometry_m.reset();
      scan.yaw_change_rad.reset();
      scan.odometry_estimated = false;
    }
  }
  if (absl::Status s = Validate(scan); !s.ok()) return s;
  const RouteTrack& track = *track_;
  Belief next = belief_;
  const double dt = started_ ? 1e-6 * static_cast<double>(scan.timestamp_us - last_timestamp_us_)
                             : 0.0;
  const bool restart = !started_ || dt > options_.reset_after_s;
  if (restart) {
    next = Prior();
  } else {
    Predict(scan, dt, &next);
  }

  // --- what to score: the heaviest hypotheses' cells and their twins.
  std::vector<size_t> order(next.sparse.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    const Hypothesis &x = next.sparse[a], &y = next.sparse[b];
    return x.mass != y.mass ? x.mass > y.mass : x.state < y.state;
  });
  double sparse_total = 0;
  for (const Hypothesis& h : next.sparse) sparse_total += h.mass;
  std::vector<int64_t> cells;
  std::unordered_set<int64_t> chosen;
  double covered = 0;
  for (size_t i : order) {
    if (covered >= (1 - 1e-4) * sparse_total ||
        static_cast<int>(chosen.size()) >= options_.max_scored_cells) {
      break;
    }
    const int64_t c = next.sparse[i].state / 2;
    covered += next.sparse[i].mass;
    if (chosen.insert(c).second) cells.push_back(c);
  }
  const size_t own_cells = cells.size();
  for (size_t i = 0; i < own_cells; ++i) {
    for (int64_t t : track.twins(cells[i])) {
      if (chosen.insert(t).second) cells.push_back(t);
    }
  }
  std::vector<int64_t> places = model_.references;
  for (int64_t c : cells) {
    const std::vector<int64_t>& p = track.places_in_cell(c);
    places.insert(places.end(), p.begin(), p.end());
  }
  std::sort(places.begin(), places.end());
  places.erase(std::unique(places.begin(), places.end()), places.end());

  const bool global =
      restart || !tracking_ || search_next_ || scans_since_global_ + 1 >= options_.global_every;
  std::vector<float> dist;
  if (absl::Status s = scorer.Score(places, &dist); !s.ok()) return s;
  if (dist.size() != places.size()) {
    return absl::InternalError(absl::StrCat("scorer: ", dist.size(), " distances for ",
                                            places.size(), " places"));
  }
  std::vector<ScoredPlace> nearest;
  if (global) {
    auto found = scorer.Nearest(options_.global_candidates);
    if (!found.ok()) return found.status();
    for (const ScoredPlace& p : *found) {
      if (p.place < 0 || p.place >= track.num_places()) {
        return absl::InternalError(absl::StrCat("scorer: place ", p.place, " outside the route's ",
                                                track.num_places(), " places"));
      }
    }
    nearest = std::move(*found);
  }

  // --- observation: per-place distance → per-cell log likelihood ratio.
  std::unordered_map<int64_t, float> distance_of;
  distance_of.reserve(places.size() + nearest.size());
  for (size_t i = 0; i < places.size(); ++i) distance_of[places[i]] = dist[i];
  for (const ScoredPlace& p : nearest) distance_of[p.place] = p.distance;
  std::vector<float> refs;
  refs.reserve(model_.references.size());
  for (int64_t r : model_.references) refs.push_back(distance_of[r]);
  const double ref = ObservationModel::Reference(refs);
  std::unordered_map<int64_t, double> own_lr;
  for (const auto& [p, d] : distance_of) {
    if (!std::isfinite(d)) continue;
    const int64_t c = track.cell_of_place(p);
    const double lr = model_.LogRatio(d, ref);
    auto [it, added] = own_lr.emplace(c, lr);
    if (!added) it->second = std::max(it->second, lr);
  }
  std::vector<std::pair<int64_t, double>> cell_lr(own_lr.begin(), own_lr.end());
  std::sort(cell_lr.begin(), cell_lr.end());
  for (auto& [c, lr] : cell_lr) {
    for (int64_t t : track.twins(c)) {
      if (auto it = own_lr.find(t); it != own_lr.end()) lr = std::max(lr, it->second);
    }
  }
  // Places beyond the global top-k are at least as far as its last one; without a
  // global search nothing is known about them (ratio 1).
  double floor_lr = 0;
  if (global && !nearest.empty()) {
    floor_lr = std::min(0.0, model_.LogRatio(nearest.back().distance, ref));
    if (static_cast<int64_t>(nearest.size()) >= track.num_places()) {
      floor_lr = std::log(model_.miss_share);  // every place was a candidate
    }
  }
  double kappa = options_.evidence_weight;
  if (scan.yaw_change_rad && dt > 0 && options_.turn_rate_rad_s > 0) {
    const double r = std::abs(*scan.yaw_change_rad) / dt / options_.turn_rate_rad_s;
    kappa /= 1 + r * r;
  }
  auto lr_of = [&](int64_t c) {
    auto it = std::lower_bound(cell_lr.begin(), cell_lr.end(), std::pair<int64_t, double>{c, -1e300});
    return it != cell_lr.end() && it->first == c ? it->second : floor_lr;
  };

  // --- update.
  for (Hypothesis& h : next.sparse) h.mass *= std::exp(kappa * lr_of(h.state / 2));
  const double states = 2.0 * static_cast<double>(track.num_cells());
  const double per_state = next.background / states;
  for (const auto& [c, lr] : cell_lr) {
    for (int d = 0; d < 2; ++d) next.sparse.push_back({c * 2 + d, per_state * std::exp(kappa * lr)});
  }
  internal::MergeByState(&next.sparse);
  next.background *= std::max(0.0, 1.0 - 2.0 * static_cast<double>(cell_lr.size()) / states) *
                     std::exp(kappa * floor_lr);
  double total = next.background + next.off_route;
  for (const Hypothesis& h : next.sparse) total += h.mass;
  if (!(total > 0) || !std::isfinite(total)) {
    next = Prior();  // cannot happen with clamped ratios; never leave a broken belief
    total = 1;
  }
  next.background /= total;
  next.off_route /= total;
  for (Hypothesis& h : next.sparse) h.mass /= total;

  // --- prune: light hypotheses go back to the background, the rest is capped.
  std::vector<Hypothesis> kept;
  kept.reserve(next.sparse.size());
  for (const Hypothesis& h : next.sparse) {
    if (h.mass < options_.prune_mass) {
      next.background += h.mass;
    } else {
      kept.push_back(h);
    }
  }
  if (static_cast<int>(kept.size()) > options_.max_hypotheses) {
    std::sort(kept.begin(), kept.end(), [](const Hypothesis& a, const Hypothesis& b) {
      return a.mass != b.mass ? a.mass > b.mass : a.state < b.state;
    });
    for (size_t i = options_.max_hypotheses; i < kept.size(); ++i) next.background += kept[i].mass;
    kept.resize(options_.max_hypotheses);
    std::sort(kept.begin(), kept.end(),
              [](const Hypothesis& a, const Hypothesis& b) { return a.state < b.state; });
  }
  next.sparse = std::move(kept);

  // --- estimate: the heaviest cell, confidence = belief around it.
  Estimate e;
  e.sequence = sequence_;
  e.global_search = global;
  e.scored_places = static_cast<int>(places.size() + nearest.size());
  e.odometry_dropped = dropped;
  e.off_route = next.off_route;
  int64_t best_cell = -1;
  double best_mass = -1, best_with = 0, best_against = 0;
  for (size_t i = 0; i < next.sparse.size();) {
    const int64_t c = next.sparse[i].state / 2;
    double with = 0, against = 0;
    for (; i < next.sparse.size() && next.sparse[i].state / 2 == c; ++i) {
      (next.sparse[i].state % 2 == 0 ? with : against) += next.sparse[i].mass;
    }
    if (with + against > best_mass) {
      best_mass = with + against;
      best_cell = c;
      best_with = with;
      best_against = against;
    }
  }
  if (best_cell < 0) {
    // Nothing but background: the best global candidate, with no confidence.
    best_cell = nearest.empty() ? 0 : track.cell_of_place(nearest.front().place);
  }
  double confidence = 0;
  for (const Hypothesis& h : next.sparse) {
    if (track.CellDistance(h.state / 2, best_cell) <= options_.confidence_radius_m) {
      confidence += h.mass;
    }
  }
  e.confidence = std::clamp(confidence, 0.0, 1.0);
  e.direction = best_against > best_with ? Direction::kAgainst : Direction::kWith;
  e.place = track.cell(best_cell).representative;
  float best_d = INFINITY;
  for (int64_t p : track.places_in_cell(best_cell)) {
    auto it = distance_of.find(p);
    if (it != distance_of.end() && it->second < best_d) {
      best_d = it->second;
      e.place = p;
    }
  }
  for (const ScoredPlace& p : nearest) {  // a candidate of the cell not among its samples
    if (track.cell_of_place(p.place) == best_cell && p.distance < best_d) {
      best_d = p.distance;
      e.place = p.place;
    }
  }
  e.pose = track.place_pose(e.place);
  if (e.direction == Direction::kAgainst) {
    e.pose.yaw = std::remainder(e.pose.yaw + M_PI, kTwoPi);
  }
  if (next.off_route >= 0.5) {
    e.state = TrackState::kOffRoute;
  } else if (e.confidence >= options_.tracking_confidence) {
    e.state = TrackState::kTracking;
  } else {
    e.state = TrackState::kLost;
  }

  // --- commit.
  belief_ = std::move(next);
  started_ = true;
  last_timestamp_us_ = scan.timestamp_us;
  ++sequence_;
  scans_since_global_ = global ? 0 : scans_since_global_ + 1;
  tracking_ = e.state == TrackState::kTracking;
  // The hypotheses stopped explaining the scans: look everywhere next time.
  search_next_ = tracking_ && lr_of(best_cell) <= 0;
  const int32_t dir = e.direction == Direction::kWith ? 0 : 1;
  if (!tracking_ || (!speed_track_.empty() &&
                     (speed_track_.back().direction != dir ||
                      track.cell(speed_track_.back().cell).run != track.cell(best_cell).run))) {
    speed_track_.clear();
  }
  if (tracking_) {
    speed_track_.push_back({scan.timestamp_us, best_cell, dir});
    const int64_t window_us = static_cast<int64_t>(options_.speed_window_s * 1e6);
    while (speed_track_.size() > 2 &&
           (scan.timestamp_us - speed_track_[1].timestamp_us >= window_us ||
            speed_track_.size() > 64)) {
      speed_track_.erase(speed_track_.begin());
    }
  }
  return e;
}

size_t SequenceFilter::MemoryBytes() const {
  return sizeof(*this) + belief_.sparse.capacity() * sizeof(Hypothesis) +
         speed_track_.capacity() * sizeof(SpeedSample) + route_id_.capacity();
}

}  // namespace radarplace::sequence
