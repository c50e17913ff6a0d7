#include "lib/sim/radar_model.h"

#include <algorithm>
#include <cmath>

#include "lib/sim/random.h"

namespace radarplace::sim {
namespace {

struct RayHit {
  double t_in, t_out, cos_incidence, rcs;
};

}  // namespace

RadarModel::RadarModel(const RadarConfig& config, uint64_t radar_seed) : config_(config) {
  const int B = config_.bins;
  const double res = config_.range_resolution_m;
  scale_ = std::pow(10.0, config_.facade_20m_counts / 20.0) * std::pow(20.0, config_.range_exponent);
  noise_power_ = std::pow(10.0, config_.noise_floor_counts / 20.0);

  const double delta = kTwoPi / config_.azimuths;
  const int K = std::max(1, config_.rays_per_azimuth);
  beam_sigma_rad_ = config_.beam_width_deg * kPi / 180.0 / 2.35482;
  beam_span_ = std::max(1, static_cast<int>(std::ceil(2.5 * beam_sigma_rad_ / delta)));
  beam_weight_.assign((2 * beam_span_ + 1) * K, 0.0f);
  double norm = 0;
  for (int j = -beam_span_; j <= beam_span_; ++j) {
    for (int k = 0; k < K; ++k) {
      const double offset = ((k + 0.5) / K - 0.5) * delta;
      const double d = j * delta - offset;
      const double w = std::exp(-d * d / (2 * beam_sigma_rad_ * beam_sigma_rad_));
      beam_weight_[(j + beam_span_) * K + k] = static_cast<float>(w);
      norm += w;
    }
  }
  for (auto& w : beam_weight_) w = static_cast<float>(w / norm);

  range_gain_.resize(B);
  ground_gain_.resize(B);
  noise_profile_.resize(B);
  ringing_.assign(B, 0.0f);
  Rng rng(radar_seed);
  const double wobble_phase = rng.Uniform(0, kTwoPi);
  for (int b = 0; b < B; ++b) {
    const double r = (b + 0.5) * res;
    range_gain_[b] = static_cast<float>(scale_ / std::pow(std::max(r, 2.0), config_.range_exponent));
    const double h = config_.sensor_height_m;
    const double grazing = h / std::sqrt(h * h + r * r);
    // Near the vehicle the fan beam's lower edge misses the ground.
    const double near_cut = r < 2.5 ? 0.0 : std::min(1.0, (r - 2.5) / 2.5);
    ground_gain_[b] = r < config_.ground_range_m
                          ? static_cast<float>(range_gain_[b] * std::pow(grazing, 1.5) * near_cut)
                          : 0.0f;
    // The receiver's noise floor is brighter close in and undulates slowly with range.
    noise_profile_[b] = static_cast<float>(
        noise_power_ * (1.0 + 2.5 * std::exp(-r / 6.0)) *
        std::pow(10.0, (1.2 * std::sin(kTwoPi * r / 57.0 + wobble_phase) - 0.04 * r / 10.0) / 20.0));
    if (r < 4.5) {
      // Near-range ringing: antenna/vehicle leakage decaying with a bin-scale ripple.
      ringing_[b] = static_cast<float>(std::pow(10.0, (205.0 - 28.0 * r) / 20.0) *
                                       (0.55 + 0.45 * std::cos(kTwoPi * b / 7.3)));
    }
  }
  // A few interference spurs at fixed ranges: faint rings through every scan.
  for (int s = 0; s < 6; ++s) {
    const int b = rng.UniformInt(200, B - 10);
    const double boost = std::pow(10.0, rng.Uniform(8, 16) / 20.0);
    noise_profile_[b] = static_cast<float>(noise_profile_[b] * boost);
    noise_profile_[b + 1] = static_cast<float>(noise_profile_[b + 1] * std::sqrt(boost));
  }
  gaussian_.resize(4096);
  for (int i = 0; i < 4096; ++i) {
    const double u = (i + 0.5) / 4096.0;
    double lo = -6, hi = 6;  // invert the normal CDF by bisection (once, at start-up)
    for (int it = 0; it < 60; ++it) {
      const double mid = 0.5 * (lo + hi);
      (0.5 * std::erfc(-mid / std::sqrt(2.0)) < u ? lo : hi) = mid;
    }
    gaussian_[i] = static_cast<float>(0.5 * (lo + hi));
  }
  texture_.resize(256);
  double mean = 0;
  for (int i = 0; i < 256; ++i) {
    texture_[i] = static_cast<float>(std::pow(10.0, rng.Normal(0, 3.5) / 10.0));
    mean += texture_[i];
  }
  for (auto& t : texture_) t = static_cast<float>(t * 256 / mean);
}

radar::PolarScan RadarModel::Render(const City& city, const Scene& scene, const Drive& drive,
                                    int64_t sweep_start_us, uint64_t seed, Buffers* buffers) const {
  std::vector<DrivePose> poses(config_.azimuths);
  for (int a = 0; a < config_.azimuths; ++a) {
    poses[a] = drive.PoseAt(sweep_start_us + static_cast<int64_t>(std::llround(a * AzimuthPeriodUs())));
  }
  return RenderFromPoses(city, scene, poses, sweep_start_us + SweepUs() / 2, seed, buffers);
}

radar::PolarScan RadarModel::RenderFromPoses(const City& city, const Scene& scene,
                                             const std::vector<DrivePose>& poses,
                                             int64_t scan_timestamp_us, uint64_t seed,
                                             Buffers* b) const {
  const int A = config_.azimuths, B = config_.bins;
  b->signal.assign(static_cast<size_t>(A) * B, 0.0f);
  b->sidelobes.assign(static_cast<size_t>(A) * B, 0.0f);
  const int metres = static_cast<int>(std::ceil(B * config_.range_resolution_m)) + 2;
  b->transmission.assign(static_cast<size_t>(A) * metres, 1.0f);
  b->strongest_bin.assign(A, -1);

  CastRays(city, scene, poses, b);
  AddPointTargets(city, poses, b);

  radar::PolarScan scan;
  scan.timestamp_us = scan_timestamp_us;
  scan.num_bins = B;
  scan.range_resolution_m = config_.range_resolution_m;
  scan.azimuth_timestamps_us.resize(A);
  scan.azimuths_rad.resize(A);
  scan.valid.assign(A, 255);
  scan.power.assign(static_cast<size_t>(A) * B, 0);
  for (int a = 0; a < A; ++a) {
    scan.azimuth_timestamps_us[a] = poses[a].timestamp_us;
    scan.azimuths_rad[a] = kTwoPi * a / A;
  }
  Finish(scene, seed, b, &scan);
  return scan;
}

std::vector<int> RadarModel::DopplerShiftBins(const std::vector<DrivePose>& poses) const {
  std::vector<int> shift(poses.size());
  for (size_t a = 0; a < poses.size(); ++a) {
    const double closing = poses[a].speed * std::cos(kTwoPi * a / poses.size());
    shift[a] = static_cast<int>(std::lround(-config_.doppler_beta_s * closing / config_.range_resolution_m));
  }
  return shift;
}

void RadarModel::CastRays(const City& city, const Scene& scene, const std::vector<DrivePose>& poses,
                          Buffers* buf) const {
  const int A = config_.azimuths, B = config_.bins, K = std::max(1, config_.rays_per_azimuth);
  const double res = config_.range_resolution_m;
  const double max_range = B * res;
  const int metres = static_cast<int>(std::ceil(max_range)) + 2;
  const double delta = kTwoPi / A;
  const MaterialGrid& grid = city.grid();
  const double cell = grid.cell_m();
  const uint64_t texture_seed = city.seed() ^ 0x7E47ull;
  float* signal = buf->signal.data();

  const Vec2 centre = poses[A / 2].position;
  std::vector<const Box*> parked;
  for (const auto& box : scene.parked) {
    if ((box.centre - centre).Norm() < max_range + 10) parked.push_back(&box);
  }
  std::vector<Box> boxes;
  std::vector<RayHit> hits;
  const std::vector<int> doppler = DopplerShiftBins(poses);
  auto deposit = [&](int a, int k, int bin, float p) {
    bin += doppler[a];
    if (bin < 0 || bin >= B) return;
    const float* w = &beam_weight_[k];
    for (int j = -beam_span_; j <= beam_span_; ++j) {
      const int row = ((a + j) % A + A) % A;
      signal[static_cast<size_t>(row) * B + bin] += p * w[(j + beam_span_) * K];
    }
  };

  for (int a = 0; a < A; ++a) {
    const DrivePose& pose = poses[a];
    const Vec2 origin = pose.position;
    boxes.clear();
    for (const Box* box : parked) boxes.push_back(*box);
    for (const auto& v : scene.moving) {
      Box box;
      if (v.BoxAt(pose.timestamp_us, &box) && (box.centre - origin).Norm() < max_range + 10) boxes.push_back(box);
    }
    // The ego vehicle never sees a car it is inside of.
    boxes.erase(std::remove_if(boxes.begin(), boxes.end(),
                               [&](const Box& x) { return (x.centre - origin).Norm() < x.half_length + 1.5; }),
                boxes.end());
    float* tprof = &buf->transmission[static_cast<size_t>(a) * metres];
    for (int k = 0; k < K; ++k) {
      const bool centre_ray = k == K / 2;
      const double bearing = pose.yaw + a * delta + ((k + 0.5) / K - 0.5) * delta;
      const Vec2 dir = Direction(bearing);
      hits.clear();
      for (const auto& box : boxes) {
        RayHit h;
        if (box.Intersect(origin, dir, &h.t_in, &h.t_out, &h.cos_incidence) && h.t_in < max_range) {
          h.rcs = box.rcs;
          hits.push_back(h);
        }
      }
      std::sort(hits.begin(), hits.end(), [](const RayHit& x, const RayHit& y) { return x.t_in < y.t_in; });
      size_t next_hit = 0;
      double T = 1.0;
      int filled_metre = 0;
      auto car_return = [&](const RayHit& h) {
        const double c = h.cos_incidence;
        const double f = 0.3 + 0.7 * c + 2.0 * std::pow(c, 16);
        const int bin_in = static_cast<int>(h.t_in / res);
        deposit(a, k, bin_in, static_cast<float>(h.rcs * f * T * range_gain_[std::min(bin_in, B - 1)]));
        const int bin_out = static_cast<int>(h.t_out / res);
        if (bin_out < B) deposit(a, k, bin_out, static_cast<float>(0.25 * h.rcs * T * range_gain_[bin_out]));
        T *= 0.3;  // a roof-mounted radar partly sees over cars
      };

      const double gx = (origin.x - grid.origin().x) / cell, gy = (origin.y - grid.origin().y) / cell;
      int ix = static_cast<int>(std::floor(gx)), iy = static_cast<int>(std::floor(gy));
      const int sx = dir.x > 0 ? 1 : -1, sy = dir.y > 0 ? 1 : -1;
      const double tdx = std::abs(dir.x) > 1e-12 ? cell / std::abs(dir.x) : 1e30;
      const double tdy = std::abs(dir.y) > 1e-12 ? cell / std::abs(dir.y) : 1e30;
      double tmx = std::abs(dir.x) > 1e-12 ? (dir.x > 0 ? (ix + 1 - gx) : (gx - ix)) * tdx : 1e30;
      double tmy = std::abs(dir.y) > 1e-12 ? (dir.y > 0 ? (iy + 1 - gy) : (gy - iy)) * tdy : 1e30;
      double t_enter = 0;
      bool blocked = false;
      while (grid.Inside(ix, iy) && t_enter < max_range) {
        const double t_exit = std::min(std::min(tmx, tmy), max_range);
        while (next_hit < hits.size() && hits[next_hit].t_in <= t_enter) car_return(hits[next_hit++]);
        if (centre_ray) {
          const int m_now = std::min(metres - 1, static_cast<int>(t_enter));
          for (; filled_metre <= m_now; ++filled_metre) tprof[filled_metre] = static_cast<float>(T);
        }
        const Cell& c = grid.at(ix, iy);
        const MaterialProperties& props = PropertiesOf(c.material);
        if (props.ground) {
          if (centre_ray && t_enter < config_.ground_range_m) {
            const double sigma = props.backscatter * (props.vegetation ? std::sqrt(scene.foliage) : 1.0) *
                                 texture_[Mix64(texture_seed ^ (static_cast<uint64_t>(ix) << 32 | static_cast<uint32_t>(iy))) & 255] * T;
            const int b0 = static_cast<int>(t_enter / res), b1 = std::min(B, static_cast<int>(t_exit / res));
            float* row = signal + static_cast<size_t>(a) * B;
            const int d = doppler[a];
            for (int bin = std::max(b0, -d); bin < std::min(b1, B - d); ++bin) row[bin + d] += static_cast<float>(sigma * ground_gain_[bin]);
          }
        } else {
          double sigma = props.backscatter;
          double trans = props.transmission;
          if (props.vegetation) {
            sigma *= scene.foliage;
            trans = 1.0 - (1.0 - trans) * std::min(1.0, scene.foliage);
          }
          double f = 1.0;
          if (c.normal != 0) {
            const double ci = std::abs(std::cos(bearing - MaterialGrid::NormalBearing(c.normal)));
            const double c2 = ci * ci, c4 = c2 * c2, c8 = c4 * c4, c24 = c8 * c8 * c8;
            f = 0.5 + 0.5 * ci + props.specular * c24;  // rough diffuse part + specular lobe
          }
          const float tex = texture_[Mix64(texture_seed ^ (static_cast<uint64_t>(ix) << 32 | static_cast<uint32_t>(iy))) & 255];
          const int bin = static_cast<int>(t_enter / res);
          if (bin < B) deposit(a, k, bin, static_cast<float>(sigma * f * tex * T * range_gain_[bin]));
          T *= trans;
          if (T < 2e-4) {
            blocked = true;
            break;
          }
        }
        t_enter = t_exit;
        if (tmx < tmy) {
          ix += sx;
          tmx += tdx;
        } else {
          iy += sy;
          tmy += tdy;
        }
      }
      if (!blocked) {
        while (next_hit < hits.size()) car_return(hits[next_hit++]);
      }
      if (centre_ray) {
        for (; filled_metre < metres; ++filled_metre) tprof[filled_metre] = static_cast<float>(blocked ? 0.0 : T);
      }
    }
  }
}

void RadarModel::AddPointTargets(const City& city, const std::vector<DrivePose>& poses, Buffers* buf) const {
  const int A = config_.azimuths, B = config_.bins;
  const double res = config_.range_resolution_m;
  const double max_range = B * res;
  const int metres = static_cast<int>(std::ceil(max_range)) + 2;
  const double delta = kTwoPi / A;
  buf->points.clear();
  city.PointsNear(poses[A / 2].position, max_range + 5, &buf->points);
  const int span = beam_span_ + 1;
  const std::vector<int> doppler = DopplerShiftBins(poses);
  for (int i : buf->points) {
    const PointScatterer& p = city.points()[i];
    const Vec2 v0 = p.position - poses[A / 2].position;
    double rel0 = std::fmod(Bearing(v0) - poses[A / 2].yaw, kTwoPi);
    if (rel0 < 0) rel0 += kTwoPi;
    const int a0 = static_cast<int>(std::lround(rel0 / delta));
    // Rows near a0 may have been swept from a different pose: scan a wider window.
    for (int j = -span - 3; j <= span + 3; ++j) {
      const int a = ((a0 + j) % A + A) % A;
      const Vec2 v = p.position - poses[a].position;
      const double r = v.Norm();
      if (r < 1.0 || r >= max_range) continue;
      const double d = Wrap(Bearing(v) - poses[a].yaw - a * delta);
      if (std::abs(d) > span * delta) continue;
      const double w = std::exp(-d * d / (2 * beam_sigma_rad_ * beam_sigma_rad_));
      const float t = buf->transmission[static_cast<size_t>(a) * metres + std::min(metres - 1, static_cast<int>(r))];
      const int bin = static_cast<int>(r / res) + doppler[a];
      if (bin < 0 || bin >= B) continue;
      const double point_law = std::pow(10.0 / std::max(r, 10.0), 0.7);  // R^-4 for points vs R^-3 surfaces
      buf->signal[static_cast<size_t>(a) * B + bin] += static_cast<float>(p.rcs * w * t * point_law * range_gain_[std::max(0, bin - doppler[a])]);
    }
  }
}

}  // namespace radarplace::sim
