#include "lib/sim/radar_settings.h"

#include <charconv>
#include <cmath>
#include <functional>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"

namespace radarplace::sim {
namespace {

// One setting: its name, how to print it, and how to set it from text (an empty
// string on success, else what was expected).
struct Setting {
  const char* name;
  std::function<std::string(const RadarConfig&)> get;
  std::function<std::string(const std::string&, RadarConfig*)> set;
};

// The shortest text that reads back as exactly `v`, so a recorded setting reproduces
// the world.
std::string Shortest(double v) {
  char buf[64];
  const auto end = std::to_chars(buf, buf + sizeof(buf), v).ptr;
  return std::string(buf, end);
}

Setting Real(const char* name, double RadarConfig::*field, double lo, double hi) {
  return {name, [field](const RadarConfig& c) { return Shortest(c.*field); },
          [field, lo, hi](const std::string& text, RadarConfig* c) -> std::string {
            double v = 0;
            if (!absl::SimpleAtod(text, &v) || !std::isfinite(v) || v < lo || v > hi) {
              return absl::StrCat("a number in [", lo, ", ", hi, "]");
            }
            c->*field = v;
            return "";
          }};
}

Setting Whole(const char* name, int RadarConfig::*field, int lo, int hi) {
  return {name, [field](const RadarConfig& c) { return absl::StrCat(c.*field); },
          [field, lo, hi](const std::string& text, RadarConfig* c) -> std::string {
            int v = 0;
            if (!absl::SimpleAtoi(text, &v) || v < lo || v > hi) {
              return absl::StrCat("a whole number in [", lo, ", ", hi, "]");
            }
            c->*field = v;
            return "";
          }};
}

Setting Switch(const char* name, bool RadarConfig::*field) {
  return {name, [field](const RadarConfig& c) { return std::string(c.*field ? "true" : "false"); },
          [field](const std::string& text, RadarConfig* c) -> std::string {
            if (text != "true" && text != "false") return "true or false";
            c->*field = text == "true";
            return "";
          }};
}

// The bounds keep a scan physical and its rendering affordable; they are not tuned.
const std::vector<Setting>& Settings() {
  static const std::vector<Setting> settings = {
      Real("beam_width_deg", &RadarConfig::beam_width_deg, 0.1, 20),
      Whole("rays_per_azimuth", &RadarConfig::rays_per_azimuth, 1, 16),
      Real("sensor_height_m", &RadarConfig::sensor_height_m, 0.1, 10),
      Real("ground_range_m", &RadarConfig::ground_range_m, 0, 500),
      Real("noise_floor_counts", &RadarConfig::noise_floor_counts, 0, 255),
      Real("facade_20m_counts", &RadarConfig::facade_20m_counts, 0, 255),
      Real("doppler_beta_s", &RadarConfig::doppler_beta_s, 0, 1),
      Real("range_exponent", &RadarConfig::range_exponent, 0, 6),
      Switch("speckle", &RadarConfig::speckle),
      Switch("noise", &RadarConfig::noise),
      Switch("artefacts", &RadarConfig::artefacts),
  };
  return settings;
}

}  // namespace

absl::Status ApplyRadarSetting(const std::string& setting, RadarConfig* config) {
  const size_t eq = setting.find('=');
  if (eq == std::string::npos || eq == 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("radar setting '", setting, "': expected name=value"));
  }
  const std::string name = setting.substr(0, eq), value = setting.substr(eq + 1);
  std::vector<std::string> names;
  for (const Setting& s : Settings()) {
    if (name != s.name) {
      names.push_back(s.name);
      continue;
    }
    RadarConfig changed = *config;
    if (std::string expected = s.set(value, &changed); !expected.empty()) {
      return absl::InvalidArgumentError(absl::StrCat("radar setting ", name, ": expected ",
                                                     expected, ", got '", value, "'"));
    }
    *config = changed;
    return absl::OkStatus();
  }
  return absl::InvalidArgumentError(absl::StrCat("unknown radar setting '", name,
                                                 "' (known: ", absl::StrJoin(names, ", "), ")"));
}

std::vector<std::string> RadarSettings(const RadarConfig& config) {
  std::vector<std::string> out;
  for (const Setting& s : Settings()) out.push_back(absl::StrCat(s.name, "=", s.get(config)));
  return out;
}

}  // namespace radarplace::sim
