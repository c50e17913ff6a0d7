// Radar odometry along a whole foray: the motion between each scan and the one before
// it (lib/radar/scan_odometry.h), at a Cartesian geometry of the caller's choosing
// (a model's, so offline results match what the map service estimates from the same
// images).
#pragma once

#include <optional>
#include <vector>

#include "absl/status/statusor.h"
#include "lib/radar/cartesian.h"
#include "lib/radar/foray.h"
#include "lib/radar/scan_odometry.h"

namespace radarplace::radar {

// Element i is the motion from scan i−1 to scan i (element 0 is always nullopt, as is
// any pair whose correlation is too flat). Errors: a scan that cannot be read or
// converted, naming its file.
absl::StatusOr<std::vector<std::optional<ScanMotion>>> ForayOdometry(
    const Foray& foray, const CartesianGeometry& geometry,
    const ScanOdometryOptions& options = {}, int threads = 2);

}  // namespace radarplace::radar
