#include "lib/sim/drive.h"

#include <algorithm>
#include <cmath>

namespace radarplace::sim {

Drive Drive::Build(const DriveSpec& spec) {
  Drive drive;
  drive.step_us_ = static_cast<int64_t>(std::llround(1e6 / spec.rate_hz));
  const Polyline& path = spec.path;
  const size_t n = path.size();
  if (n < 2) {
    drive.poses_.push_back({spec.start_us, n ? path[0] : Vec2{}, 0, 0});
    drive.segments_.push_back(DriveSegment::kNormal);
    return drive;
  }
  const auto arc = ArcLengths(path);
  // Speed limit from curvature (turning angle over the neighbouring spacing).
  std::vector<double> v(n);
  for (size_t i = 0; i < n; ++i) {
    double limit = i < spec.speed_limit.size() ? spec.speed_limit[i] : 8.0;
    if (i > 0 && i + 1 < n) {
      const Vec2 a = path[i] - path[i - 1], b = path[i + 1] - path[i];
      const double turn = std::abs(Wrap(Bearing(b) - Bearing(a)));
      const double ds = 0.5 * (a.Norm() + b.Norm());
      const double kappa = ds > 1e-6 ? turn / ds : 0.0;
      if (kappa > 1e-6) limit = std::min(limit, std::sqrt(spec.lateral_accel / kappa));
    }
    v[i] = std::max(0.0, limit);
  }
  std::vector<bool> stop_here(n, false);
  std::vector<double> idle(n, 0.0);
  for (const auto& s : spec.stops) {
    if (s.path_index < n) {
      stop_here[s.path_index] = true;
      idle[s.path_index] += s.idle_s;
      v[s.path_index] = 0.0;
    }
  }
  v.front() = 0.0;
  v.back() = 0.0;
  // Smooth the curvature limit a little (it is noisy at polyline vertices).
  std::vector<double> smooth = v;
  for (size_t i = 2; i + 2 < n; ++i) {
    if (!stop_here[i]) smooth[i] = std::min(v[i], (v[i - 2] + v[i - 1] + v[i] + v[i + 1] + v[i + 2]) / 5.0);
  }
  v = smooth;
  for (size_t i = 1; i < n; ++i) v[i] = std::min(v[i], std::sqrt(v[i - 1] * v[i - 1] + 2 * spec.accel * (arc[i] - arc[i - 1])));
  for (size_t i = n - 1; i-- > 0;) v[i] = std::min(v[i], std::sqrt(v[i + 1] * v[i + 1] + 2 * spec.decel * (arc[i + 1] - arc[i])));

  const double dt = 1.0 / spec.rate_hz;
  const double min_speed = 0.4;  // creep through speed-0 points that are not stops
  double s = 0;
  int64_t t = spec.start_us;
  size_t seg = 1;
  auto emit = [&](double speed) {
    while (seg + 1 < n && arc[seg] < s) ++seg;
    const size_t i0 = seg - 1;
    const double len = arc[seg] - arc[i0];
    const double f = len > 0 ? std::clamp((s - arc[i0]) / len, 0.0, 1.0) : 0.0;
    // Heading from a chord a little ahead and behind: a smooth yaw, as an INS reports.
    const Vec2 back = PointAt(path, arc, s - 1.0, nullptr);
    const Vec2 ahead = PointAt(path, arc, s + 1.0, nullptr);
    DrivePose p;
    p.timestamp_us = t;
    p.position = path[i0] + (path[seg] - path[i0]) * f;
    p.yaw = Wrap(Bearing(ahead - back));
    p.speed = speed;
    drive.poses_.push_back(p);
    drive.segments_.push_back(i0 < spec.segment.size() ? spec.segment[f < 0.5 ? i0 : seg] : DriveSegment::kNormal);
    t += drive.step_us_;
  };
  size_t next_stop = 0;
  auto stop_after = [&](double pos) {
    while (next_stop < n && (!stop_here[next_stop] || arc[next_stop] < pos - 1e-9)) ++next_stop;
    return next_stop;
  };
  while (true) {
    const size_t k = std::min<size_t>(std::upper_bound(arc.begin(), arc.end(), s) - arc.begin(), n - 1);
    const size_t k0 = k > 0 ? k - 1 : 0;
    const double len = arc[k] - arc[k0];
    const double f = len > 0 ? (s - arc[k0]) / len : 0.0;
    double speed = std::max(min_speed, v[k0] + (v[k] - v[k0]) * f);
    emit(speed);
    if (s >= arc.back() - 1e-9) break;
    double next_s = std::min(arc.back(), s + speed * dt);
    const size_t stop = stop_after(s);
    if (stop < n && arc[stop] <= next_s) {
      s = arc[stop];
      const int idle_steps = static_cast<int>(std::round(idle[stop] * spec.rate_hz));
      for (int i = 0; i < idle_steps; ++i) emit(0.0);
      stop_here[stop] = false;  // served
      continue;
    }
    s = next_s;
  }
  return drive;
}

DrivePose Drive::PoseAt(int64_t timestamp_us) const {
  if (timestamp_us <= poses_.front().timestamp_us) return poses_.front();
  if (timestamp_us >= poses_.back().timestamp_us) return poses_.back();
  const size_t i = static_cast<size_t>((timestamp_us - poses_.front().timestamp_us) / step_us_);
  const DrivePose& a = poses_[std::min(i, poses_.size() - 2)];
  const DrivePose& b = poses_[std::min(i + 1, poses_.size() - 1)];
  const double f = b.timestamp_us > a.timestamp_us
                       ? static_cast<double>(timestamp_us - a.timestamp_us) / (b.timestamp_us - a.timestamp_us)
                       : 0.0;
  DrivePose p;
  p.timestamp_us = timestamp_us;
  p.position = a.position + (b.position - a.position) * f;
  p.yaw = Wrap(a.yaw + Wrap(b.yaw - a.yaw) * f);
  p.speed = a.speed + (b.speed - a.speed) * f;
  return p;
}

void Drive::Truncate(int64_t end_us) {
  size_t keep = poses_.size();
  while (keep > 2 && poses_[keep - 1].timestamp_us > end_us) --keep;
  poses_.resize(keep);
  segments_.resize(keep);
}

DriveSegment Drive::SegmentAt(int64_t timestamp_us) const {
  if (timestamp_us <= poses_.front().timestamp_us) return segments_.front();
  const size_t i = static_cast<size_t>((timestamp_us - poses_.front().timestamp_us) / step_us_);
  return segments_[std::min(i, segments_.size() - 1)];
}

}  // namespace radarplace::sim
