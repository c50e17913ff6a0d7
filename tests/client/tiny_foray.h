// Writes small Oxford-format forays for the client tests: a straight street lined
// with point reflectors, scanned from a list of poses. Scans depend only on where the
// vehicle is, so a query near a teach pose yields a similar image (and, through any
// embedder that preserves image similarity, a nearby match).
#pragma once

#include <string>
#include <vector>

#include "absl/status/status.h"
#include "lib/radar/ground_truth.h"

namespace radarplace::client::testing {

inline constexpr int kTinyAzimuths = 400;
inline constexpr int kTinyBins = 600;  // 26 m: enough for a 32 m, 1 m/px image

// Poses every `step_m` along y = lateral_m from x = start_m, `count` of them, heading yaw.
std::vector<radar::Pose2D> StraightDrive(double start_m, double step_m, int count,
                                         double lateral_m, double yaw);

// DIR/radar.timestamps, DIR/radar/<ts>.png, DIR/gps/ins.csv; scans 0.25 s apart.
absl::Status WriteTinyForay(const std::string& dir, const std::vector<radar::Pose2D>& poses,
                            int64_t first_timestamp_us = 1'600'000'000'000'000);

}  // namespace radarplace::client::testing
