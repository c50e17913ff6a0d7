// Named settings of the simulated radar (RadarConfig), so that a world can be rendered
// by a radar other than the one the shipped model was trained on: a wider beam, another
// range law, a louder noise floor... That is how a model's dependence on one sensor's
// look is measured without real data. Only settings that keep the Oxford layout (400
// azimuths, 3,768 bins of 4.38 cm, 4 Hz) can be changed, so every reader and model
// reads the result as it reads the default.
#pragma once

#include <string>
#include <vector>

#include "absl/status/status.h"
#include "lib/sim/radar_model.h"

namespace radarplace::sim {

// Applies one "name=value" to `config`. Names: beam_width_deg, rays_per_azimuth,
// sensor_height_m, ground_range_m, noise_floor_counts, facade_20m_counts,
// doppler_beta_s, range_exponent, speckle, noise, artefacts (the last three take
// true/false). Errors name the setting and the expected value; an unknown name lists
// the known ones.
absl::Status ApplyRadarSetting(const std::string& setting, RadarConfig* config);

// Every changeable setting of `config` as "name=value", in the order above (what
// simulation.json records and ApplyRadarSetting reads back).
std::vector<std::string> RadarSettings(const RadarConfig& config);

}  // namespace radarplace::sim
