// The FMCW scanning-radar sensor model (Navtech CTS350-X-like, Oxford geometry).
//
// For each azimuth, rays are cast from the sensor pose at that azimuth's own time
// (motion during the sweep) through the rasterised city; every cell a ray crosses
// scatters according to its material, the incidence angle and the power left after
// the cells in front of it (occlusion; vegetation, fences and low walls partly
// transparent). Returns are spread over the 1.8° beam, blurred by the range point
// spread with sidelobes, attenuated with range, joined by multipath ghosts, receiver
// saturation and near-range ringing, multiplied by speckle, added to a structured
// noise floor and log-compressed to 8 bits (2 counts per dB).
//
// Thread-safety: a RadarModel is immutable and may be shared by threads; each
// thread renders into its own RadarModel::Buffers.
#pragma once

#include <cstdint>
#include <vector>

#include "lib/radar/polar_scan.h"
#include "lib/sim/city.h"
#include "lib/sim/drive.h"
#include "lib/sim/scene.h"

namespace radarplace::sim {

struct RadarConfig {
  int azimuths = radar::kOxfordAzimuths;
  int bins = radar::kOxfordBins;
  double range_resolution_m = radar::kOxfordRangeResolutionM;
  double rotation_hz = 4.0;
  double beam_width_deg = 1.8;    // horizontal −3 dB width
  int rays_per_azimuth = 3;       // sub-rays integrating the beam
  double sensor_height_m = 2.0;   // over the ground (grazing angle of ground clutter)
  double ground_range_m = 70;     // ground clutter beyond this is below the noise floor
  // dB levels, in output counts (2 counts per dB): the noise floor's mean power and
  // the level of a normal-incidence facade cell at 20 m.
  double noise_floor_counts = 36;
  double facade_20m_counts = 215;
  // Range–Doppler coupling of the sawtooth chirp: a static target closing at v m/s
  // reads β·v metres nearer (β = carrier / chirp slope; ~0.05 s for Navtech units).
  double doppler_beta_s = 0.049;
  double range_exponent = 2.4;    // extended-target law: R^-3 for a filled beam, less after the receiver's range gain
  // Switches for tests that need a clean signal.
  bool speckle = true;
  bool noise = true;
  bool artefacts = true;          // sidelobes, ghosts, saturation tail, ringing, interference
};

class RadarModel {
 public:
  explicit RadarModel(const RadarConfig& config, uint64_t radar_seed = 0x4E415654ull);

  const RadarConfig& config() const { return config_; }
  // Azimuth row a is captured at sweep_start + a · AzimuthPeriodUs().
  double AzimuthPeriodUs() const { return 1e6 / (config_.rotation_hz * config_.azimuths); }
  int64_t SweepUs() const { return static_cast<int64_t>(1e6 / config_.rotation_hz); }

  // Scratch memory for one thread.
  struct Buffers {
    std::vector<float> signal;     // A × B linear power
    std::vector<float> sidelobes;  // A × B
    std::vector<float> transmission;  // A × metres: power left along each azimuth
    std::vector<int> strongest_bin;   // per azimuth
    std::vector<int> points;
  };

  // Renders one sweep starting at `sweep_start_us`, poses from `drive`. The scan's
  // timestamp is the middle of the sweep; `seed` drives speckle and noise.
  radar::PolarScan Render(const City& city, const Scene& scene, const Drive& drive,
                          int64_t sweep_start_us, uint64_t seed, Buffers* buffers) const;
  // Same with explicit per-azimuth sensor poses (tests).
  radar::PolarScan RenderFromPoses(const City& city, const Scene& scene,
                                   const std::vector<DrivePose>& azimuth_poses,
                                   int64_t scan_timestamp_us, uint64_t seed, Buffers* buffers) const;

 private:
  void CastRays(const City& city, const Scene& scene, const std::vector<DrivePose>& poses,
                Buffers* b) const;
  void AddPointTargets(const City& city, const std::vector<DrivePose>& poses, Buffers* b) const;
  // Per azimuth, the Doppler range shift in bins (ego motion against the static world).
  std::vector<int> DopplerShiftBins(const std::vector<DrivePose>& poses) const;
  void Finish(const Scene& scene, uint64_t seed, Buffers* b, radar::PolarScan* scan) const;

  RadarConfig config_;
  double scale_ = 1;          // linear power of σ = 1 at 1 m
  double noise_power_ = 1;
  double beam_sigma_rad_ = 0;
  int beam_span_ = 2;         // azimuths either side that a ray feeds
  std::vector<float> beam_weight_;    // [(j + span) · K + k]
  std::vector<float> range_gain_;     // per bin: scale · R^-n
  std::vector<float> ground_gain_;    // per bin: range gain × grazing loss (0 beyond range)
  std::vector<float> noise_profile_;  // per bin: structured noise floor (linear)
  std::vector<float> ringing_;        // per bin: near-range ringing (linear)
  std::vector<float> gaussian_;       // 4096 quantiles of N(0, 1): speckle I/Q components
  std::vector<float> texture_;        // 256 log-normal cell texture factors
};

}  // namespace radarplace::sim
