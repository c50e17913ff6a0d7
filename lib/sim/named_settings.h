// A table of named settings of a simulator configuration (RadarConfig, CityConfig):
// each setting reads "name=value", checks its value against bounds and prints itself
// in the shortest text that reads back exactly, so that simulation.json records a
// world that can be made again. radar_settings.h and city_settings.h are its tables.
#pragma once

#include <charconv>
#include <cmath>
#include <functional>
#include <string>
#include <type_traits>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"

namespace radarplace::sim {

template <typename Config>
struct NamedSetting {
  const char* name;
  std::function<std::string(const Config&)> get;
  // Sets the value from text: "" on success, else what was expected.
  std::function<std::string(const std::string&, Config*)> set;
};

// The shortest text that reads back as exactly `v`.
inline std::string ShortestText(double v) {
  char buf[64];
  const auto end = std::to_chars(buf, buf + sizeof(buf), v).ptr;
  return std::string(buf, end);
}

// A number in [lo, hi]: real for a double member, whole for an int one. `field` maps a
// (const or not) Config* to the member's address, e.g. [](auto* c) { return &c->roads.block_m; }.
template <typename Config, typename Field, typename Number>
NamedSetting<Config> NumberSetting(const char* name, Field field, Number lo, Number hi) {
  constexpr bool kReal = std::is_floating_point_v<Number>;
  return {name,
          [field](const Config& c) {
            if constexpr (kReal) return ShortestText(*field(&c));
            else return absl::StrCat(*field(&c));
          },
          [field, lo, hi](const std::string& text, Config* c) -> std::string {
            Number v = 0;
            bool parsed = false;
            if constexpr (kReal) parsed = absl::SimpleAtod(text, &v) && std::isfinite(v);
            else parsed = absl::SimpleAtoi(text, &v);
            if (!parsed || v < lo || v > hi) {
              return absl::StrCat(kReal ? "a number in [" : "a whole number in [", lo, ", ", hi, "]");
            }
            *field(c) = v;
            return "";
          }};
}

template <typename Config, typename Field>
NamedSetting<Config> RealSetting(const char* name, Field field, double lo, double hi) {
  return NumberSetting<Config>(name, field, lo, hi);
}

template <typename Config, typename Field>
NamedSetting<Config> WholeSetting(const char* name, Field field, int lo, int hi) {
  return NumberSetting<Config>(name, field, lo, hi);
}

template <typename Config, typename Field>
NamedSetting<Config> SwitchSetting(const char* name, Field field) {
  return {name,
          [field](const Config& c) {
            return std::string(*field(&c) ? "true" : "false");
          },
          [field](const std::string& text, Config* c) -> std::string {
            if (text != "true" && text != "false") return "true or false";
            *field(c) = text == "true";
            return "";
          }};
}

// Applies one "name=value" of `table` to `config`; `what` names the kind of setting in
// errors ("radar setting beam_width_deg: expected ..."). A refused setting changes
// nothing; an unknown name lists the known ones.
template <typename Config>
absl::Status ApplyNamedSetting(const std::vector<NamedSetting<Config>>& table, const char* what,
                               const std::string& setting, Config* config) {
  const size_t eq = setting.find('=');
  if (eq == std::string::npos || eq == 0) {
    return absl::InvalidArgumentError(
        absl::StrCat(what, " setting '", setting, "': expected name=value"));
  }
  const std::string name = setting.substr(0, eq), value = setting.substr(eq + 1);
  std::vector<std::string> names;
  for (const NamedSetting<Config>& s : table) {
    if (name != s.name) {
      names.push_back(s.name);
      continue;
    }
    Config changed = *config;
    if (std::string expected = s.set(value, &changed); !expected.empty()) {
      return absl::InvalidArgumentError(
          absl::StrCat(what, " setting ", name, ": expected ", expected, ", got '", value, "'"));
    }
    *config = changed;
    return absl::OkStatus();
  }
  return absl::InvalidArgumentError(absl::StrCat("unknown ", what, " setting '", name,
                                                 "' (known: ", absl::StrJoin(names, ", "), ")"));
}

// Every setting of `table` as "name=value", in the table's order.
template <typename Config>
std::vector<std::string> ListNamedSettings(const std::vector<NamedSetting<Config>>& table,
                                           const Config& config) {
  std::vector<std::string> out;
  for (const NamedSetting<Config>& s : table) {
    out.push_back(absl::StrCat(s.name, "=", s.get(config)));
  }
  return out;
}

}  // namespace radarplace::sim
