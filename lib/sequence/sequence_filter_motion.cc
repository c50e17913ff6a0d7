// SequenceFilter's motion model (Predict): how far the vehicle went since the previous
// scan (odometry, the tracked speed, or a bounded speed range), as a kernel over the
// track's cells, and the rare events — a U-turn, leaving the route, being moved.
#include <algorithm>
#include <cmath>
#include <numeric>

#include "lib/sequence/merge_by_state.h"
#include "lib/sequence/sequence_filter.h"

namespace radarplace::sequence {
namespace {

double Phi(double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); }
double SmallPhi(double z) { return std::exp(-0.5 * z * z) / std::sqrt(2 * M_PI); }
// ∫ Φ: the antiderivative behind the CDF of a uniform blurred by a Gaussian.
double IntegratedPhi(double z) { return z * Phi(z) + SmallPhi(z); }

// CDF at x of U[a, b] convolved with N(0, σ²).
double BlurredUniformCdf(double x, double a, double b, double sigma) {
  if (b - a < 1e-9 * sigma) return Phi((x - a) / sigma);
  return sigma / (b - a) * (IntegratedPhi((x - a) / sigma) - IntegratedPhi((x - b) / sigma));
}

double EventProbability(double rate_hz, double dt) { return 1.0 - std::exp(-rate_hz * dt); }
}  // namespace

std::optional<double> SequenceFilter::TrackedSpeed() const {
  if (speed_track_.size() < 2) return std::nullopt;
  const SpeedSample &last = speed_track_.back(), &first = speed_track_.front();
  const double span_s = 1e-6 * static_cast<double>(last.timestamp_us - first.timestamp_us);
  if (span_s < 0.5 * options_.speed_window_s) return std::nullopt;
  const double ds = track_->cell(last.cell).s - track_->cell(first.cell).s;
  const double along = (last.direction == 0 ? ds : -ds) / span_s;
  if (along < -1.0) return std::nullopt;  // the estimates went backwards: no speed to trust
  return std::clamp(along, options_.min_speed_mps, options_.max_speed_mps);
}

std::vector<double> SequenceFilter::MotionKernel(const ScanInput& scan, double dt,
                                                 int64_t* first_shift) const {
  const double cell = track_->options().cell_m;
  struct Component {
    double share, a, b, sigma;
  };
  std::vector<Component> parts;
  const double blur = options_.position_sigma_m;
  // Without (trusted) odometry: a speed range, mostly narrowed to the tracked speed.
  auto add_speed_model = [&](double share) {
    const Component wide{share, options_.min_speed_mps * dt, options_.max_speed_mps * dt, blur};
    const std::optional<double> v = TrackedSpeed();
    if (v && options_.tracked_speed_share > 0) {
      parts.push_back({share * options_.tracked_speed_share, *v * (1 - options_.speed_margin) * dt,
                       *v * (1 + options_.speed_margin) * dt, blur});
      parts.push_back({share * (1 - options_.tracked_speed_share), wide.a, wide.b, wide.sigma});
    } else {
      parts.push_back(wide);
    }
  };
  if (scan.odometry_m) {
    const double d = *scan.odometry_m;
    const bool estimated = scan.odometry_estimated;
    const double s = estimated ? options_.estimated_odometry_sigma_m +
                                     options_.estimated_odometry_sigma_share * d
                               : options_.odometry_sigma_m + options_.odometry_sigma_share * d;
    const double share = estimated ? options_.estimated_odometry_share : 1.0;
    parts.push_back({share, d, d, std::sqrt(s * s + blur * blur)});
    if (share < 1) add_speed_model(1 - share);
  } else {
    add_speed_model(1.0);
  }
  double lo = 1e300, hi = -1e300;
  for (const Component& c : parts) {
    lo = std::min(lo, c.a - 5 * c.sigma);
    hi = std::max(hi, c.b + 5 * c.sigma);
  }
  const int64_t k0 = static_cast<int64_t>(std::floor(lo / cell + 0.5));
  const int64_t k1 = static_cast<int64_t>(std::ceil(hi / cell - 0.5));
  std::vector<double> w(static_cast<size_t>(k1 - k0 + 1), 0.0);
  for (int64_t k = k0; k <= k1; ++k) {
    double p = 0;
    for (const Component& c : parts) {
      p += c.share * (BlurredUniformCdf((k + 0.5) * cell, c.a, c.b, c.sigma) -
                      BlurredUniformCdf((k - 0.5) * cell, c.a, c.b, c.sigma));
    }
    w[k - k0] = std::max(0.0, p);
  }
  const double total = std::accumulate(w.begin(), w.end(), 0.0);
  for (double& x : w) x /= total;
  *first_shift = k0;
  return w;
}

double SequenceFilter::YawLikelihood(double yaw, double track_change) const {
  const double sigma = options_.yaw_sigma_rad, o = options_.yaw_outlier_share;
  const double z = (yaw - track_change) / sigma;
  return (1 - o) * SmallPhi(z) / sigma + o / (2 * options_.yaw_outlier_range_rad);
}

double SequenceFilter::YawReference(double yaw, double distance_m) const {
  const std::vector<double>& h = track_->curvature_histogram();
  const int half = RouteTrack::kCurvatureBins / 2;
  double p = 0;
  for (int b = 0; b < RouteTrack::kCurvatureBins; ++b) {
    if (h[b] > 0) p += h[b] * YawLikelihood(yaw, (b - half) * RouteTrack::kCurvatureBinWidth * distance_m);
  }
  return p;
}

double SequenceFilter::YawRatio(double yaw, double track_change, double reference) const {
  const double ratio = std::clamp(YawLikelihood(yaw, track_change) / reference, 0.02, 50.0);
  return std::pow(ratio, options_.evidence_weight);
}

void SequenceFilter::Predict(const ScanInput& scan, double dt, Belief* b) const {
  int64_t k0 = 0;
  const std::vector<double> kernel = MotionKernel(scan, dt, &k0);
  // Heading evidence: the route's reference at the distance this scan most likely drove.
  const bool weigh_yaw = scan.yaw_change_rad.has_value();
  double yaw_reference = 1;
  if (weigh_yaw) {
    double mean_cells = 0;
    for (size_t k = 0; k < kernel.size(); ++k) mean_cells += kernel[k] * static_cast<double>(k0 + static_cast<int64_t>(k));
    const double distance = scan.odometry_m ? *scan.odometry_m : std::abs(mean_cells) * track_->options().cell_m;
    yaw_reference = YawReference(*scan.yaw_change_rad, distance);
  }
  double p_flip = EventProbability(options_.flip_rate_hz, dt);
  if (scan.yaw_change_rad) p_flip += std::min(1.0, std::abs(*scan.yaw_change_rad) / M_PI);
  p_flip = std::min(p_flip, 0.5);
  const double p_leave = EventProbability(options_.leave_rate_hz, dt);
  const double p_return = EventProbability(options_.return_rate_hz, dt);
  const double p_kidnap = EventProbability(options_.kidnap_rate_hz, dt);

  std::vector<Hypothesis> moved;
  moved.reserve(b->sparse.size() * kernel.size() * 2);
  double sparse_total = 0, left_run = 0;
  // Moves `share` of mass at cell `from` along the run of cell `onto` (its own, or a
  // twin's at a junction) in direction `d` by the kernel. With `weigh`, each move is
  // weighed by the yaw evidence for the heading change it makes: the chords' change,
  // plus `turn` (π when the direction along the teach runs changes at a junction).
  auto spread = [&](int64_t from, int64_t onto, int d, double share, bool weigh, double turn) {
    const int64_t sign = d == 0 ? 1 : -1;
    for (size_t k = 0; k < kernel.size(); ++k) {
      if (kernel[k] <= 0) continue;
      const int64_t step = sign * (k0 + static_cast<int64_t>(k));
      if (!track_->InRun(onto, step)) {
        left_run += share * kernel[k];  // drove past the end of the taught stretch
        continue;
      }
      double w = 1.0;
      if (weigh) {
        const double chords = track_->HeadingChange(from, onto + step);
        const double change = turn == 0 ? chords : std::remainder(chords + turn, 2 * M_PI);
        w = YawRatio(*scan.yaw_change_rad, change, yaw_reference);
      }
      moved.push_back({(onto + step) * 2 + d, share * kernel[k] * w});
    }
  };
  for (const Hypothesis& h : b->sparse) {
    sparse_total += h.mass;
    const int64_t c = h.state / 2;
    const int dir = static_cast<int>(h.state % 2);
    double m = h.mass * (1 - p_leave - p_kidnap);
    const std::vector<int64_t>& twins = track_->twins(c);
    if (weigh_yaw && !twins.empty() && options_.junction_share > 0) {
      const double junction = m * options_.junction_share;
      m -= junction;
      const double per_branch = junction / (2.0 * static_cast<double>(twins.size()));
      for (int64_t t : twins) {
        for (int d = 0; d < 2; ++d) spread(c, t, d, per_branch, true, d != dir ? M_PI : 0.0);
      }
    }
    for (int flip = 0; flip < 2; ++flip) {
      const double share = m * (flip ? p_flip : 1 - p_flip);
      if (share <= 0) continue;
      // A U-turn's own heading change is not the track's: only straight-on moves are
      // weighed.
      spread(c, c, flip ? 1 - dir : dir, share, weigh_yaw && !flip, 0.0);
    }
  }
  internal::MergeByState(&moved);
  const double off = b->off_route, bg = b->background;
  b->sparse = std::move(moved);
  b->off_route = off * (1 - p_return) + (sparse_total + bg) * p_leave + left_run;
  b->background = bg * (1 - p_leave) + sparse_total * p_kidnap + off * p_return;
}

}  // namespace radarplace::sequence

