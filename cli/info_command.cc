// radarplace info FORAY: what a foray holds (format, scans, time span, distance,
// range resolution, ground truth), read from its index without decoding every scan.
#include <cstdio>

#include "cli/command.h"
#include "lib/common/arg_parser.h"
#include "lib/radar/foray.h"

namespace radarplace::cli {
namespace {

int RunInfo(const std::vector<std::string>& args) {
  ArgParser parser("radarplace info", "Describes a radar foray (Oxford Radar RobotCar or MulRan).");
  parser.Positional("foray", "foray folder (Oxford: radar.timestamps + radar/; MulRan: "
                             "sensor_data/radar/polar/)")
      .Flag("no-scan", "do not decode the first scan (skips the scan-shape line)");
  if (auto exit_code = parser.ParseOrExitCode(args)) return *exit_code;
  absl::StatusOr<radar::Foray> foray = radar::Foray::Open(parser.Get("foray"));
  if (!foray.ok()) return parser.Failure(foray.status());
  std::printf("foray:            %s\n", foray->dir().c_str());
  std::printf("format:           %s\n", radar::ForayFormatName(foray->format()));
  std::printf("scans:            %zu\n", foray->size());
  std::printf("duration:         %.3f s\n", foray->duration_s());
  if (foray->size() > 1) {
    std::printf("scan rate:        %.3f Hz\n", (foray->size() - 1) / foray->duration_s());
  }
  std::printf("range resolution: %.5f m per bin\n", foray->range_resolution_m());
  std::printf("ground truth:     %s\n", foray->has_ground_truth() ? "yes" : "no");
  if (foray->has_ground_truth()) {
    std::printf("distance driven:  %.1f m\n", foray->distance_driven_m());
  } else {
    std::printf("distance driven:  unknown (no ground truth)\n");
  }
  if (!parser.GetBool("no-scan")) {
    absl::StatusOr<radar::PolarScan> scan = foray->ReadScan(0);
    if (!scan.ok()) return parser.Failure(scan.status());
    int valid = 0;
    for (int a = 0; a < scan->num_azimuths(); ++a) valid += scan->is_valid(a);
    std::printf("scan shape:       %d azimuths x %d bins (%.1f m), %d valid azimuths in scan 0\n",
                scan->num_azimuths(), scan->num_bins, scan->num_bins * scan->range_resolution_m,
                valid);
  }
  return 0;
}

}  // namespace
}  // namespace radarplace::cli

RADARPLACE_COMMAND(info, "info", "describe a radar foray (format, scans, duration, distance)",
                   radarplace::cli::RunInfo);
