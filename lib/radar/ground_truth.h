// Ground-truth poses of a foray and their interpolation to scan times.
//
// Sources: Oxford `gps/ins.csv` (northing, easting, yaw per INS sample) and MulRan
// `global_pose.csv` (ns timestamp, then a 3×4 row-major [R|t]). Positions are metric
// (UTM or the dataset's local frame); yaw is heading in radians.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/statusor.h"

namespace radarplace::radar {

struct Pose2D {
  double x = 0;    // northing (Oxford) or x (MulRan), metres
  double y = 0;    // easting (Oxford) or y (MulRan), metres
  double yaw = 0;  // radians, (-π, π]
};

struct TimedPose {
  int64_t timestamp_us = 0;
  Pose2D pose;
};

// Parses an Oxford INS file (header row naming at least timestamp, northing, easting,
// yaw; columns found by name). Errors name the file, the line and the bad field.
// Timestamps must be strictly increasing.
absl::StatusOr<std::vector<TimedPose>> ReadOxfordIns(const std::string& path);

// Parses MulRan global_pose.csv: `ts_ns, r11,r12,r13,tx, r21,r22,r23,ty, r31,r32,r33,tz`
// (no header); yaw = atan2(r21, r11).
absl::StatusOr<std::vector<TimedPose>> ReadMulRanGlobalPose(const std::string& path);

// Linear interpolation of position and of yaw along the shorter arc (so +179° and
// −179° interpolate through 180°, not through 0). Times outside the track clamp to
// its ends. `track` must be non-empty and increasing.
Pose2D InterpolatePose(const std::vector<TimedPose>& track, int64_t timestamp_us);

// Wraps an angle into (-π, π].
double WrapAngle(double radians);

// Euclidean distance between two poses' positions, metres.
double PlanarDistance(const Pose2D& a, const Pose2D& b);

}  // namespace radarplace::radar
