// Named settings of the simulated city (CityConfig), so that a world can be built by a
// city generator other than the one the shipped model was trained in: longer or shorter
// blocks, straighter or more winding streets, another mix of street sides. That is how
// a model's dependence on one town's look is measured without real data. The city's
// extent stays the preset's.
#pragma once

#include <string>
#include <vector>

#include "absl/status/status.h"
#include "lib/sim/city.h"

namespace radarplace::sim {

// Applies one "name=value" to `config`. Names: block_m, jitter_m, warp_m,
// remove_fraction, diagonal_fraction, curved_fraction, roundabout_fraction (the road
// network), terrace_fraction, commercial_fraction, park_fraction, wall_fraction,
// open_fraction (the street sides; the rest are detached houses). Errors name the
// setting and the expected value; an unknown name lists the known ones.
absl::Status ApplyCitySetting(const std::string& setting, CityConfig* config);

// What no single setting can check: the street-side fractions must leave a share
// (possibly 0) for detached houses, so they sum to at most 1.
absl::Status CheckCityConfig(const CityConfig& config);

// Every changeable setting of `config` as "name=value", in the order above (what
// simulation.json records and ApplyCitySetting reads back).
std::vector<std::string> CitySettings(const CityConfig& config);

}  // namespace radarplace::sim
