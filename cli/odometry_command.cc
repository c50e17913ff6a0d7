// radarplace odometry FORAY: radar odometry between consecutive scans (what the map
// service estimates for a stream that sends no odometry), compared with the foray's
// ground truth when it has one.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <vector>

#include "cli/command.h"
#include "lib/common/arg_parser.h"
#include "lib/common/quantile.h"
#include "lib/radar/foray.h"
#include "lib/radar/foray_odometry.h"

namespace radarplace::cli {
namespace {

int RunOdometry(const std::vector<std::string>& args) {
  ArgParser parser("radarplace odometry",
                   "Radar odometry between consecutive scans of a foray (distance driven and yaw "
                   "change), with its error against the foray's ground truth when present.");
  parser.Positional("foray", "foray folder (Oxford or MulRan)")
      .Option("width", "PIXELS", "Cartesian image width (the model's)", "128")
      .Option("resolution", "M", "metres per pixel (the model's)", "1.0")
      .Option("csv", "FILE", "write one line per scan pair to FILE")
      .Option("threads", "N", "worker threads", "2");
  if (auto exit_code = parser.ParseOrExitCode(args)) return *exit_code;
  auto width = parser.GetInt("width");
  if (!width.ok() || *width < 16 || *width > 2048) {
    return parser.UsageError("--width: expected 16..2048");
  }
  auto resolution = parser.GetDouble("resolution");
  if (!resolution.ok() || !(*resolution > 0) || *resolution > 100) {
    return parser.UsageError("--resolution: expected metres per pixel in (0, 100]");
  }
  auto threads = parser.GetInt("threads");
  if (!threads.ok() || *threads < 1 || *threads > 256) {
    return parser.UsageError("--threads: expected 1..256");
  }
  auto foray = radar::Foray::Open(parser.Get("foray"));
  if (!foray.ok()) return parser.Failure(foray.status());
  radar::CartesianGeometry geometry;
  geometry.width = static_cast<int>(*width);
  geometry.metres_per_pixel = *resolution;
  auto motion = radar::ForayOdometry(*foray, geometry, {}, static_cast<int>(*threads));
  if (!motion.ok()) return parser.Failure(motion.status());
  std::ofstream csv;
  if (!parser.Get("csv").empty()) {
    csv.open(parser.Get("csv"));
    if (!csv) return parser.Failure("--csv: cannot write " + parser.Get("csv"));
    csv << "scan,timestamp_us,distance_m,forward_m,right_m,yaw_change_rad,response,"
           "truth_distance_m,truth_yaw_change_rad\n";
  }
  const auto& poses = foray->poses();
  std::vector<double> d_err, yaw_err, rel_err;
  size_t estimated = 0;
  for (size_t i = 1; i < motion->size(); ++i) {
    const auto& m = (*motion)[i];
    double td = NAN, tyaw = NAN;
    if (foray->has_ground_truth()) {
      td = radar::PlanarDistance(poses[i - 1], poses[i]);
      tyaw = radar::WrapAngle(poses[i].yaw - poses[i - 1].yaw);
    }
    if (m) {
      ++estimated;
      if (std::isfinite(td)) {
        d_err.push_back(std::abs(m->distance_m - td));
        yaw_err.push_back(std::abs(radar::WrapAngle(m->yaw_change_rad - tyaw)));
        if (td > 0.5) rel_err.push_back(std::abs(m->distance_m - td) / td);
      }
    }
    if (csv.is_open()) {
      csv << i << ',' << foray->timestamps_us()[i] << ',';
      if (m) {
        csv << m->distance_m << ',' << m->forward_m << ',' << m->right_m << ','
            << m->yaw_change_rad << ',' << m->response;
      } else {
        csv << ",,,,";
      }
      csv << ',' << (std::isfinite(td) ? std::to_string(td) : "") << ','
          << (std::isfinite(tyaw) ? std::to_string(tyaw) : "") << '\n';
    }
  }
  const size_t pairs = motion->empty() ? 0 : motion->size() - 1;
  std::printf("scan pairs:  %zu, estimated %zu (%.1f %%)\n", pairs, estimated,
              pairs ? 100.0 * estimated / pairs : 0.0);
  if (!d_err.empty()) {
    for (auto* errors : {&d_err, &rel_err, &yaw_err}) std::sort(errors->begin(), errors->end());
    auto q = [](const std::vector<double>& sorted, double p) { return NearestRankQuantile(sorted, p); };
    std::printf("distance:    |error| median %.3f m, p90 %.3f m, p99 %.3f m; relative median %.1f %%\n",
                q(d_err, 0.5), q(d_err, 0.9), q(d_err, 0.99), 100 * q(rel_err, 0.5));
    constexpr double kDeg = 180 / M_PI;
    std::printf("yaw change:  |error| median %.2f deg, p90 %.2f deg, p99 %.2f deg\n",
                q(yaw_err, 0.5) * kDeg, q(yaw_err, 0.9) * kDeg, q(yaw_err, 0.99) * kDeg);
  } else if (!foray->has_ground_truth()) {
    std::printf("no ground truth: errors not computed\n");
  }
  return 0;
}

}  // namespace
}  // namespace radarplace::cli

RADARPLACE_COMMAND(odometry, "odometry",
                   "radar odometry between consecutive scans, with its error against ground truth",
                   radarplace::cli::RunOdometry);
