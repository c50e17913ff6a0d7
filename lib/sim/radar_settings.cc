#include "lib/sim/radar_settings.h"

#include "lib/sim/named_settings.h"

namespace radarplace::sim {
namespace {

// The bounds keep a scan physical and its rendering affordable; they are not tuned.
const std::vector<NamedSetting<RadarConfig>>& Settings() {
  using C = RadarConfig;
  static const std::vector<NamedSetting<C>> settings = {
      RealSetting<C>("beam_width_deg", [](auto* c) { return &c->beam_width_deg; }, 0.1, 20),
      WholeSetting<C>("rays_per_azimuth", [](auto* c) { return &c->rays_per_azimuth; }, 1, 16),
      RealSetting<C>("sensor_height_m", [](auto* c) { return &c->sensor_height_m; }, 0.1, 10),
      RealSetting<C>("ground_range_m", [](auto* c) { return &c->ground_range_m; }, 0, 500),
      RealSetting<C>("noise_floor_counts", [](auto* c) { return &c->noise_floor_counts; }, 0, 255),
      RealSetting<C>("facade_20m_counts", [](auto* c) { return &c->facade_20m_counts; }, 0, 255),
      RealSetting<C>("doppler_beta_s", [](auto* c) { return &c->doppler_beta_s; }, 0, 1),
      RealSetting<C>("range_exponent", [](auto* c) { return &c->range_exponent; }, 0, 6),
      SwitchSetting<C>("speckle", [](auto* c) { return &c->speckle; }),
      SwitchSetting<C>("noise", [](auto* c) { return &c->noise; }),
      SwitchSetting<C>("artefacts", [](auto* c) { return &c->artefacts; }),
  };
  return settings;
}

}  // namespace

absl::Status ApplyRadarSetting(const std::string& setting, RadarConfig* config) {
  return ApplyNamedSetting(Settings(), "radar", setting, config);
}

std::vector<std::string> RadarSettings(const RadarConfig& config) {
  return ListNamedSettings(Settings(), config);
}

}  // namespace radarplace::sim
