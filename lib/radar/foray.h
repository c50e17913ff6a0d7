// A foray: one drive's radar scans, in time order, plus optional ground truth.
//
// Oxford layout:  DIR/radar.timestamps ("<ts_us> <chunk>" lines), DIR/radar/<ts_us>.png,
//                 DIR/gps/ins.csv (optional ground truth).
// MulRan layout:  DIR/sensor_data/radar/polar/<ts_ns>.png, DIR/global_pose.csv (optional);
//                 also accepted with DIR pointing at the polar folder's parent tree.
//
// Opening reads only the index and the ground truth; scans are decoded on demand,
// so a 10,000-scan foray costs a few hundred kB until scans are read.
// Thread-safe after Open(): ReadScan may be called from many threads.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "lib/radar/ground_truth.h"
#include "lib/radar/polar_scan.h"

namespace radarplace::radar {

enum class ForayFormat { kOxford, kMulRan };
const char* ForayFormatName(ForayFormat format);

class Foray {
 public:
  // Detects the layout and reads the index (and ground truth when present). Errors:
  // missing directory, no recognised layout, empty index, non-increasing timestamps,
  // a malformed index or CSV line — each naming the file and line.
  static absl::StatusOr<Foray> Open(const std::string& dir);

  const std::string& dir() const { return dir_; }
  ForayFormat format() const { return format_; }
  size_t size() const { return timestamps_us_.size(); }
  const std::vector<int64_t>& timestamps_us() const { return timestamps_us_; }
  double range_resolution_m() const;
  // Seconds from the first to the last scan.
  double duration_s() const;

  bool has_ground_truth() const { return !poses_.empty(); }
  // One pose per scan, interpolated to the scan's timestamp; empty without ground truth.
  const std::vector<Pose2D>& poses() const { return poses_; }
  // Path length along the interpolated scan poses, metres (0 without ground truth).
  double distance_driven_m() const;

  std::string scan_path(size_t index) const;
  // Decodes scan `index` from disk. Errors name the file.
  absl::StatusOr<PolarScan> ReadScan(size_t index) const;

 private:
  std::string dir_;
  ForayFormat format_ = ForayFormat::kOxford;
  std::vector<int64_t> timestamps_us_;
  std::vector<std::string> files_;  // relative to dir_
  std::vector<Pose2D> poses_;
};

}  // namespace radarplace::radar
