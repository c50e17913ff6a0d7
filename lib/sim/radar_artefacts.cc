// The receiver half of the sensor model: range point spread and sidelobes, azimuth
// sidelobes, multipath ghosts, saturation, near-range ringing, structured noise
// floor, speckle and the 8-bit log compression.
#include <algorithm>
#include <cmath>
#include <cstring>

#include "lib/sim/radar_model.h"
#include "lib/sim/random.h"

namespace radarplace::sim {
namespace {

inline float FastLog2(float x) {
  uint32_t i;
  std::memcpy(&i, &x, 4);
  const float e = static_cast<float>(static_cast<int>((i >> 23) & 255) - 127);
  i = (i & 0x7FFFFFu) | 0x3F800000u;
  float m;
  std::memcpy(&m, &i, 4);
  return e + (-0.34484843f * m + 2.02466578f) * m - 0.67487759f;
}
constexpr float kCountsPerLog2 = 20.0f * 0.30102999566f;

constexpr int kRangeSidelobeSpan = 30;
constexpr int kAzimuthSidelobeSpan = 10;

}  // namespace

void RadarModel::Finish(const Scene& scene, uint64_t seed, Buffers* buf, radar::PolarScan* scan) const {
  const int A = config_.azimuths, B = config_.bins;
  float* S = buf->signal.data();
  float* Q = buf->sidelobes.data();
  Rng rng(seed);

  // Range point spread: the main lobe covers a few bins (true resolution is coarser than the bin).
  std::vector<float> tmp(B + 4, 0.0f);
  for (int a = 0; a < A; ++a) {
    float* row = S + static_cast<size_t>(a) * B;
    std::memcpy(tmp.data() + 2, row, B * sizeof(float));
    for (int b = 0; b < B; ++b) {
      const float* t = tmp.data() + b + 2;
      row[b] = 0.40f * t[0] + 0.24f * (t[-1] + t[1]) + 0.06f * (t[-2] + t[2]);
    }
  }

  if (config_.artefacts) {
    float range_lobe[kRangeSidelobeSpan + 1];
    for (int d = 0; d <= kRangeSidelobeSpan; ++d) {
      range_lobe[d] = d < 3 ? 0.0f
                            : static_cast<float>(std::pow(10.0, -3.8) / (1.0 + (d / 6.0) * (d / 6.0)));
    }
    float azimuth_lobe[kAzimuthSidelobeSpan + 1];
    for (int j = 0; j <= kAzimuthSidelobeSpan; ++j) {
      azimuth_lobe[j] = j < 3 ? 0.0f : static_cast<float>(std::pow(10.0, -3.6) * std::exp(-(j - 3) / 2.5));
    }
    const float strong = static_cast<float>(noise_power_ * 1000.0);
    const int ghost_min_bin = static_cast<int>(5.0 / config_.range_resolution_m);
    for (int a = 0; a < A; ++a) {
      const float* row = S + static_cast<size_t>(a) * B;
      float* qrow = Q + static_cast<size_t>(a) * B;
      float best = strong;
      int best_bin = -1;
      for (int b = 0; b < B; ++b) {
        const float p = row[b];
        if (p <= strong) continue;
        if (b > ghost_min_bin && p > best) {
          best = p;
          best_bin = b;
        }
        for (int d = 3; d <= kRangeSidelobeSpan; ++d) {
          if (b - d >= 0) qrow[b - d] += p * range_lobe[d];
          if (b + d < B) qrow[b + d] += p * range_lobe[d];
        }
        for (int j = 3; j <= kAzimuthSidelobeSpan; ++j) {
          Q[static_cast<size_t>((a + j) % A) * B + b] += p * azimuth_lobe[j];
          Q[static_cast<size_t>((a - j + A) % A) * B + b] += p * azimuth_lobe[j];
        }
      }
      buf->strongest_bin[a] = best_bin;
      // Multipath ghost: sensor → reflector → vehicle/ground → reflector → sensor
      // returns a faint copy of the strongest echo at twice its range.
      if (best_bin > 0) {
        const int g = 2 * best_bin + 1;
        const float level = best * static_cast<float>(std::pow(10.0, -2.3));
        for (int d = -3; d <= 3; ++d) {
          if (g + d >= 0 && g + d < B) qrow[g + d] += level * (1.0f - std::abs(d) / 4.0f);
        }
      }
    }
  }

  // Per-scan noise structure: azimuth gain wander and the odd interference burst.
  std::vector<float> azimuth_gain(A);
  double g = rng.Normal(0, 1.5);
  for (int a = 0; a < A; ++a) {
    g = 0.85 * g + rng.Normal(0, 0.8);
    azimuth_gain[a] = static_cast<float>(std::pow(10.0, (g + 2.0 * scene.noise_db) / 20.0));
  }
  int burst_row = -1, burst_width = 0;
  std::vector<float> burst_noise;
  if (config_.artefacts && config_.noise && rng.Bernoulli(0.15)) {
    // Interference from another radar: a few azimuths of raised, range-modulated noise.
    burst_row = rng.UniformInt(0, A - 1);
    burst_width = rng.UniformInt(1, 3);
    const double phase = rng.Uniform(0, kTwoPi);
    burst_noise.resize(B);
    for (int b = 0; b < B; ++b) burst_noise[b] = static_cast<float>(noise_power_ * std::pow(10.0, 1.1 + 0.6 * std::sin(b / 23.0 + phase)));
  }
  const float sat = static_cast<float>(std::pow(10.0, 246.0 / 20.0));
  const float gain_counts = static_cast<float>(2.0 * scene.gain_db);
  uint8_t* out = scan->power.data();
  uint64_t bits = 0;
  int bits_left = 0;
  int ring_bins = 0;
  while (ring_bins < B && ringing_[ring_bins] > 0) ++ring_bins;
  std::vector<float> sum(B), in_phase(B + 2), quadrature(B + 2);
  // Simple passes per row (not one branchy loop) so the compiler vectorises them.
  for (int a = 0; a < A; ++a) {
    const float* row = S + static_cast<size_t>(a) * B;
    const float* qrow = Q + static_cast<size_t>(a) * B;
    uint8_t* orow = out + static_cast<size_t>(a) * B;
    float* v = sum.data();
    float peak = 0;
    for (int b = 0; b < B; ++b) {
      v[b] = row[b] + qrow[b];
      peak = std::max(peak, v[b]);
    }
    const float ring_scale = static_cast<float>(1.0 + 0.12 * rng.Normal());
    if (config_.artefacts) {
      if (peak > sat) {
        // Receiver saturation: a strong echo leaves a decaying tail behind it.
        float tail = 0;
        for (int b = 0; b < B; ++b) {
          if (v[b] > sat) tail = std::max(tail, 0.03f * v[b]);
          v[b] += tail;
          tail *= 0.965f;
        }
      }
      for (int b = 0; b < ring_bins; ++b) v[b] += ringing_[b] * ring_scale;
    }
    if (config_.noise) {
      const float g = azimuth_gain[a];
      for (int b = 0; b < B; ++b) v[b] += noise_profile_[b] * g;
      if (burst_row >= 0 && ((a - burst_row + A) % A) < burst_width) {
        for (int b = 0; b < B; ++b) v[b] += burst_noise[b];
      }
    }
    if (config_.speckle) {
      // Speckle: the power of a complex Gaussian sum of scatterers (exponential), its
      // I/Q smoothed over neighbouring bins because the true range resolution is
      // coarser than a bin, so adjacent bins' speckle is correlated (~0.44 in power).
      for (int b = 0; b < B + 2; ++b) {
        if (bits_left < 2) {
          bits = rng.Next();
          bits_left = 5;
        }
        in_phase[b] = gaussian_[bits & 4095];
        quadrature[b] = gaussian_[(bits >> 12) & 4095];
        bits >>= 24;
        bits_left -= 2;
      }
      for (int b = 0; b < B; ++b) {
        const float i = 0.5f * in_phase[b] + in_phase[b + 1] + 0.5f * in_phase[b + 2];
        const float q = 0.5f * quadrature[b] + quadrature[b + 1] + 0.5f * quadrature[b + 2];
        v[b] *= (i * i + q * q) * (1.0f / 3.0f);  // unit mean
      }
    }
    for (int b = 0; b < B; ++b) v[b] = kCountsPerLog2 * FastLog2(std::max(v[b], 1e-6f)) + gain_counts;
    for (int b = 0; b < B; ++b) {
      float x = v[b];
      if (x > 225.0f) x = 225.0f + 30.0f * (1.0f - std::exp(-(x - 225.0f) / 30.0f));  // soft compression
      orow[b] = static_cast<uint8_t>(static_cast<int>(std::clamp(x, 0.0f, 255.0f) + 0.5f));
    }
  }
}

}  // namespace radarplace::sim
