// Writing simulated forays in the Oxford Radar RobotCar layout:
//   DIR/radar.timestamps   "<ts_us> 0" per scan
//   DIR/radar/<ts_us>.png  Oxford polar PNG (via radar::WriteOxfordScan)
//   DIR/gps/ins.csv        50 Hz INS ground truth with the dataset's exact header
// Scans are rendered by a pool of threads; each scan's content depends only on its
// foray and index (per-scan seeds), so the bytes do not depend on the thread count.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "lib/sim/city.h"
#include "lib/sim/drive.h"
#include "lib/sim/radar_model.h"
#include "lib/sim/scene.h"

namespace radarplace::sim {

// Local metres → UTM: the simulated city sits in Oxford's UTM zone (30U).
inline constexpr double kUtmNorthingOrigin = 5734000.0;
inline constexpr double kUtmEastingOrigin = 619000.0;

struct ForayPlan {
  std::string name;       // directory name under the output folder
  std::string role;       // "train", "map" or "query"
  Drive drive;
  Scene scene;
  uint64_t seed = 0;      // per-foray seed; scan k uses DeriveSeed(seed, k)
  int num_scans = 0;
  int64_t first_sweep_us = 0;  // sweep k starts at first_sweep_us + k · sweep period

  int64_t SweepStartUs(int k, const RadarModel& model) const { return first_sweep_us + k * model.SweepUs(); }
};

// Creates DIR/radar and DIR/gps and writes gps/ins.csv. Errors name the file.
absl::Status WriteForayGroundTruth(const std::string& dir, const ForayPlan& plan);
// radar.timestamps, written last so that an interrupted run leaves no index
// pointing at missing scans.
absl::Status WriteForayIndex(const std::string& dir, const ForayPlan& plan, const RadarModel& model);
absl::Status WriteInsCsv(const std::string& path, const Drive& drive);
// Renders and writes scan k of `plan` into DIR/radar/.
absl::Status WriteForayScan(const std::string& dir, const ForayPlan& plan, int k, const City& city,
                            const RadarModel& model, RadarModel::Buffers* buffers);

// Renders every scan of every plan with `threads` workers (output dirs: out_dir/name),
// reporting progress on stderr when `show_progress`. Returns the first error.
absl::Status WriteForays(const std::string& out_dir, const std::vector<ForayPlan>& plans,
                         const City& city, const RadarModel& model, int threads, bool show_progress);

}  // namespace radarplace::sim
