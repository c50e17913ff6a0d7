// radarplace render FORAY --scan I --out PNG: a polar and a Cartesian picture of one
// scan side by side, so a person can check what the readers and the conversion see.
#include <cstdio>

#include "absl/strings/str_cat.h"
#include "cli/command.h"
#include "lib/common/arg_parser.h"
#include "lib/radar/foray.h"
#include "lib/radar/preview.h"

namespace radarplace::cli {
namespace {

int RunRender(const std::vector<std::string>& args) {
  ArgParser parser("radarplace render",
                   "Writes one scan as a PNG: polar (azimuth down, range across) on the left, "
                   "Cartesian (ahead up) on the right.");
  parser.Positional("foray", "foray folder (Oxford or MulRan)")
      .Option("scan", "I", "scan index, 0-based", "0")
      .Option("out", "PNG", "output image", "", /*required=*/true)
      .Option("width", "W", "Cartesian image width in pixels", "256")
      .Option("resolution", "M", "Cartesian metres per pixel", "0.5");
  if (auto exit_code = parser.ParseOrExitCode(args)) return *exit_code;
  absl::StatusOr<int64_t> index = parser.GetInt("scan");
  absl::StatusOr<int64_t> width = parser.GetInt("width");
  absl::StatusOr<double> resolution = parser.GetDouble("resolution");
  for (const absl::Status& s : {index.status(), width.status(), resolution.status()}) {
    if (!s.ok()) return parser.UsageError(s.message());
  }
  if (*width < 2 || *width > 4096 || !(*resolution > 0)) {
    return parser.UsageError("--width must be 2..4096 and --resolution > 0");
  }
  absl::StatusOr<radar::Foray> foray = radar::Foray::Open(parser.Get("foray"));
  if (!foray.ok()) return parser.Failure(foray.status());
  if (*index < 0 || static_cast<size_t>(*index) >= foray->size()) {
    return parser.UsageError(absl::StrCat("--scan ", *index, " is out of range: the foray has ",
                                          foray->size(), " scans"));
  }
  absl::StatusOr<radar::PolarScan> scan = foray->ReadScan(static_cast<size_t>(*index));
  if (!scan.ok()) return parser.Failure(scan.status());
  radar::CartesianGeometry geometry;
  geometry.width = static_cast<int>(*width);
  geometry.metres_per_pixel = *resolution;
  if (absl::Status s = radar::WriteScanPreview(*scan, geometry, parser.Get("out")); !s.ok()) {
    return parser.Failure(s);
  }
  std::printf("wrote %s: scan %lld (t = %lld us), polar %d x %d | Cartesian %d px at %.3f m/px\n",
              parser.Get("out").c_str(), static_cast<long long>(*index),
              static_cast<long long>(scan->timestamp_us), scan->num_azimuths(), scan->num_bins,
              geometry.width, geometry.metres_per_pixel);
  return 0;
}

}  // namespace
}  // namespace radarplace::cli

RADARPLACE_COMMAND(render, "render", "write a polar + Cartesian picture of one scan",
                   radarplace::cli::RunRender);
