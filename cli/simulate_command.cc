// radarplace simulate: writes a synthetic city's forays in the Oxford layout.
#include <malloc.h>

#include <algorithm>
#include <cstdio>
#include <thread>

#include "absl/strings/str_cat.h"
#include "cli/command.h"
#include "lib/common/arg_parser.h"
#include "lib/sim/city_settings.h"
#include "lib/sim/radar_settings.h"
#include "lib/sim/scenario.h"

namespace {

int RunSimulate(const std::vector<std::string>& args) {
  radarplace::ArgParser parser("radarplace simulate",
                               "Generate a synthetic radar city and write its forays (Oxford format): "
                               "DIR/train-NN, DIR/map, DIR/query, DIR/world.png, DIR/simulation.json.");
  parser.Option("out", "DIR", "output directory", "", /*required=*/true)
      .Option("preset", "NAME", "tiny | demo | benchmark", "demo")
      .Option("seed", "N", "world and foray seed", "1")
      .List("radar", "NAME=VALUE",
            "a radar other than the default renders the scans, e.g. beam_width_deg=2.8 "
            "range_exponent=2 (settings: beam_width_deg, rays_per_azimuth, sensor_height_m, "
            "ground_range_m, noise_floor_counts, facade_20m_counts, doppler_beta_s, "
            "range_exponent, speckle, noise, artefacts; recorded in simulation.json)")
      .List("city", "NAME=VALUE",
            "a city generator other than the default builds the world, e.g. block_m=120 "
            "curved_fraction=0.6 (settings: block_m, jitter_m, warp_m, remove_fraction, "
            "diagonal_fraction, curved_fraction, roundabout_fraction, terrace_fraction, "
            "commercial_fraction, park_fraction, wall_fraction, open_fraction; recorded in "
            "simulation.json)")
      .Option("train-forays", "N",
              "training forays to write (default: the preset's; 0 for a world that is only "
              "evaluated on: its map and query are the same either way)")
      .Option("threads", "N", "render threads (0: all cores)", "0")
      .Flag("quiet", "no progress bar");
  if (auto exit_code = parser.ParseOrExitCode(args)) return *exit_code;
  auto preset = radarplace::sim::PresetByName(parser.Get("preset"));
  auto seed = parser.GetInt("seed");
  auto threads = parser.GetInt("threads");
  for (const absl::Status& s : {preset.status(), seed.status(), threads.status()}) {
    if (!s.ok()) return parser.UsageError(s.message());
  }
  if (*seed < 0 || *threads < 0) {
    return parser.UsageError("--seed and --threads must be non-negative");
  }
  // Every scan allocates and frees a few MB; above glibc's default mmap threshold
  // each one is a fresh mapping that page-faults in again. Keeping them on the heap
  // cuts the run's CPU time by about a fifth (measured on the tiny preset).
  mallopt(M_MMAP_THRESHOLD, 64 << 20);
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
  radarplace::sim::SimulationOptions options;
  options.out_dir = parser.Get("out");
  options.preset = *preset;
  options.seed = static_cast<uint64_t>(*seed);
  if (!parser.Get("train-forays").empty()) {
    auto train = parser.GetInt("train-forays");
    if (!train.ok() || *train < 0 || *train > 99) {
      return parser.UsageError("--train-forays: expected a whole number in [0, 99], got '" +
                               parser.Get("train-forays") + "'");
    }
    options.preset.train_forays = static_cast<int>(*train);
  }
  for (const std::string& setting : parser.GetList("radar")) {
    if (absl::Status s = radarplace::sim::ApplyRadarSetting(setting, &options.radar); !s.ok()) {
      return parser.UsageError(absl::StrCat("--radar: ", s.message()));
    }
  }
  for (const std::string& setting : parser.GetList("city")) {
    if (absl::Status s = radarplace::sim::ApplyCitySetting(setting, &options.city); !s.ok()) {
      return parser.UsageError(absl::StrCat("--city: ", s.message()));
    }
  }
  if (absl::Status s = radarplace::sim::CheckCityConfig(options.city); !s.ok()) {
    return parser.UsageError(absl::StrCat("--city: ", s.message()));
  }
  options.threads = *threads > 0 ? static_cast<int>(*threads)
                                 : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  options.show_progress = !parser.GetBool("quiet");
  auto summary = radarplace::sim::Simulate(options);
  if (!summary.ok()) return parser.Failure(summary.status());
  int total = 0;
  for (const auto& f : summary->forays) {
    std::fprintf(stdout, "%-9s %-5s %5d scans %7.1f s %7.0f m  reversed %d  other-lane %d  stationary %d\n",
                 f.name.c_str(), f.role.c_str(), f.scans, f.duration_s, f.distance_m, f.reversed_scans,
                 f.other_lane_scans, f.stationary_scans);
    total += f.scans;
  }
  std::fprintf(stdout, "wrote %d scans to %s (world %.1f s, scans %.1f s, %.1f scans/s)\n", total,
               options.out_dir.c_str(), summary->world_s, summary->render_s,
               summary->render_s > 0 ? total / summary->render_s : 0.0);
  return 0;
}

}  // namespace

RADARPLACE_COMMAND(simulate, "simulate", "generate a synthetic city and its radar forays", RunSimulate);
