#include "lib/sim/city_settings.h"

#include "absl/strings/str_cat.h"
#include "lib/sim/named_settings.h"

namespace radarplace::sim {
namespace {

// The bounds keep the road network a lattice whose neighbouring junctions cannot meet
// (two jitters of at most 40 m against blocks of at least 100 m) and the generation
// affordable; they are not tuned. Edge removal keeps the network connected itself.
const std::vector<NamedSetting<CityConfig>>& Settings() {
  using C = CityConfig;
  static const std::vector<NamedSetting<C>> settings = {
      RealSetting<C>("block_m", [](auto* c) { return &c->roads.block_m; }, 100, 400),
      RealSetting<C>("jitter_m", [](auto* c) { return &c->roads.jitter_m; }, 0, 40),
      RealSetting<C>("warp_m", [](auto* c) { return &c->roads.warp_m; }, 0, 80),
      RealSetting<C>("remove_fraction", [](auto* c) { return &c->roads.remove_fraction; }, 0, 0.3),
      RealSetting<C>("diagonal_fraction", [](auto* c) { return &c->roads.diagonal_fraction; }, 0, 0.5),
      RealSetting<C>("curved_fraction", [](auto* c) { return &c->roads.curved_fraction; }, 0, 1),
      RealSetting<C>("roundabout_fraction", [](auto* c) { return &c->roads.roundabout_fraction; },
                     0, 0.5),
      RealSetting<C>("terrace_fraction", [](auto* c) { return &c->terrace_fraction; }, 0, 1),
      RealSetting<C>("commercial_fraction", [](auto* c) { return &c->commercial_fraction; }, 0, 1),
      RealSetting<C>("park_fraction", [](auto* c) { return &c->park_fraction; }, 0, 1),
      RealSetting<C>("wall_fraction", [](auto* c) { return &c->wall_fraction; }, 0, 1),
      RealSetting<C>("open_fraction", [](auto* c) { return &c->open_fraction; }, 0, 1),
  };
  return settings;
}

}  // namespace

absl::Status ApplyCitySetting(const std::string& setting, CityConfig* config) {
  return ApplyNamedSetting(Settings(), "city", setting, config);
}

absl::Status CheckCityConfig(const CityConfig& c) {
  const double sides =
      c.terrace_fraction + c.commercial_fraction + c.park_fraction + c.wall_fraction + c.open_fraction;
  if (sides > 1 + 1e-9) {
    return absl::InvalidArgumentError(absl::StrCat(
        "city settings: terrace_fraction + commercial_fraction + park_fraction + wall_fraction + "
        "open_fraction must be at most 1 (the rest are detached houses), got ", sides));
  }
  return absl::OkStatus();
}

std::vector<std::string> CitySettings(const CityConfig& config) {
  return ListNamedSettings(Settings(), config);
}

}  // namespace radarplace::sim
