// A vehicle's drive as a timed 2-D pose track (the ground truth), built from a
// driving path, per-point speed limits and stops.
//
// The speed profile respects lateral-acceleration limits in bends and bounded
// acceleration/braking, and the vehicle idles for the requested time at each stop,
// so a foray has stationary stretches just as real ones do.
// A plain value type; const methods are thread-safe.
#pragma once

#include <cstdint>
#include <vector>

#include "lib/sim/geometry.h"

namespace radarplace::sim {

struct DrivePose {
  int64_t timestamp_us = 0;
  Vec2 position;
  double yaw = 0;    // heading bearing, radians
  double speed = 0;  // m/s along the heading
};

// What the vehicle was doing at a pose, for tests and the simulation summary.
enum class DriveSegment : uint8_t { kNormal = 0, kOtherLane = 1, kReversed = 2, kTurnAround = 3 };

struct DriveStop {
  size_t path_index = 0;  // where on the path (index into the path points)
  double idle_s = 0;
};

struct DriveSpec {
  Polyline path;                       // where the sensor goes (lane offsets applied)
  std::vector<double> speed_limit;     // m/s, one per path point
  std::vector<DriveSegment> segment;   // one per path point (optional: empty = normal)
  std::vector<DriveStop> stops;
  double lateral_accel = 2.0;          // m/s² allowed in bends
  double accel = 2.0, decel = 2.8;     // m/s² (brisk town driving)
  double rate_hz = 50;                 // pose rate (the Oxford INS rate)
  int64_t start_us = 0;
};

class Drive {
 public:
  static Drive Build(const DriveSpec& spec);

  const std::vector<DrivePose>& poses() const { return poses_; }
  const std::vector<DriveSegment>& segments() const { return segments_; }
  int64_t start_us() const { return poses_.front().timestamp_us; }
  int64_t end_us() const { return poses_.back().timestamp_us; }
  // Linear interpolation (yaw along the shorter arc), clamped at the ends.
  DrivePose PoseAt(int64_t timestamp_us) const;
  DriveSegment SegmentAt(int64_t timestamp_us) const;
  // Drops poses after `end_us` (keeps at least two).
  void Truncate(int64_t end_us);

 private:
  std::vector<DrivePose> poses_;
  std::vector<DriveSegment> segments_;  // per pose
  int64_t step_us_ = 20000;
};

}  // namespace radarplace::sim
