// The simulated data sets: presets, the forays driven through one city, and the
// `simulate` job that writes them.
//
// Output layout (other tools depend on it):
//   DIR/train-00, DIR/train-01, …   training forays (random routes, junction stops)
//   DIR/map, DIR/query              the test pair over the same route; the query has
//                                   lateral offsets, an other-lane stretch and a
//                                   reversed stretch (the paper's `rev`)
//   DIR/world.png                   the city with every trajectory drawn
//   DIR/simulation.json             preset, seed, forays, scan counts, segments
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "lib/sim/city.h"
#include "lib/sim/foray_writer.h"
#include "lib/sim/radar_model.h"

namespace radarplace::sim {

struct SimulationPreset {
  std::string name;
  double extent_m = 1500;   // city side
  int train_forays = 3;
  int train_scans = 300;    // per training foray
  int test_scans = 300;     // map and query, each
};

// "tiny", "demo" or "benchmark"; an error lists the known names.
absl::StatusOr<SimulationPreset> PresetByName(const std::string& name);

// Where in the query route the special stretches are (fractions of its length).
struct QueryLayout {
  double other_lane_begin = 0.30, other_lane_end = 0.45;
  double turn_at = 0.80;        // U-turn here, then drive back…
  double reversed_length = 0.20;  // …this fraction of the route, backwards
};

// Plans every foray of a preset (deterministic in `seed`): training forays first,
// then "map" and "query".
std::vector<ForayPlan> PlanForays(const City& city, const SimulationPreset& preset, uint64_t seed,
                                  const RadarModel& model, const QueryLayout& layout = {});

struct SimulationOptions {
  std::string out_dir;
  SimulationPreset preset;
  uint64_t seed = 1;
  RadarConfig radar;  // the radar that renders every scan (lib/sim/radar_settings.h)
  CityConfig city;    // the city generator's settings (lib/sim/city_settings.h); the
                      // extent is the preset's
  int threads = 2;
  bool show_progress = true;
};

struct ForaySummary {
  std::string name, role;
  int scans = 0;
  double duration_s = 0, distance_m = 0;
  int reversed_scans = 0, other_lane_scans = 0, stationary_scans = 0;
};

struct SimulationSummary {
  std::vector<ForaySummary> forays;
  double world_s = 0, render_s = 0;  // wall-clock seconds: city generation, scans
};

// Generates the city and writes every foray, world.png and simulation.json.
absl::StatusOr<SimulationSummary> Simulate(const SimulationOptions& options);

// The city a preset and seed produce (what Simulate draws in).
City MakeCity(const SimulationPreset& preset, uint64_t seed, CityConfig config = {});

}  // namespace radarplace::sim
