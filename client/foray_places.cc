#include "client/foray_places.h"

#include <algorithm>

#include "absl/strings/str_cat.h"

namespace radarplace::client {

v1::Pose ToWirePose(const radar::Pose2D& pose) {
  v1::Pose out;
  out.set_x_m(pose.x);
  out.set_y_m(pose.y);
  out.set_yaw_rad(pose.yaw);
  return out;
}

absl::StatusOr<std::unique_ptr<ForayPlaceSource>> ForayPlaceSource::Open(
    const std::string& dir, const ScanPreparer& preparer, size_t every, size_t limit) {
  auto foray = radar::Foray::Open(dir);
  if (!foray.ok()) return foray.status();
  if (!foray->has_ground_truth()) {
    return absl::FailedPreconditionError(absl::StrCat(
        dir, ": a teach run needs ground-truth poses (gps/ins.csv or global_pose.csv), none found"));
  }
  every = std::max<size_t>(every, 1);
  size_t count = (foray->size() + every - 1) / every;
  if (limit > 0) count = std::min(count, limit);
  return std::unique_ptr<ForayPlaceSource>(
      new ForayPlaceSource(std::move(*foray), preparer, every, count));
}

absl::Status ForayPlaceSource::Read(size_t index, v1::TeachPlace* place) {
  if (index >= count_) {
    return absl::OutOfRangeError(absl::StrCat("place ", index, " of ", count_));
  }
  const size_t scan_index = ScanIndex(index);
  auto scan = foray_.ReadScan(scan_index);
  if (!scan.ok()) return scan.status();
  auto wire = preparer_.Prepare(*scan);
  if (!wire.ok()) {
    return absl::Status(wire.status().code(),
                        absl::StrCat(foray_.scan_path(scan_index), ": ", wire.status().message()));
  }
  *place->mutable_pose() = ToWirePose(foray_.poses()[scan_index]);
  *place->mutable_scan() = std::move(*wire);
  return absl::OkStatus();
}

}  // namespace radarplace::client
