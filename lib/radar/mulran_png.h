// MulRan polar PNG: 8-bit grey, B = 3360 rows (range) × A = 400 columns (azimuth),
// transposed relative to Oxford, no metadata columns, 200 m / 3360 per bin.
// Azimuths are evenly spaced 2π·a/A; every row is valid; each azimuth's time is the
// scan's time (MulRan stores one timestamp, in ns, per file name).
// Thread-safe: the functions share no state.
#pragma once

#include <string>

#include "absl/status/statusor.h"
#include "lib/radar/polar_scan.h"

namespace radarplace::radar {

absl::StatusOr<PolarScan> ReadMulRanScan(const std::string& path, int64_t timestamp_us);
// The same from a PNG's encoded bytes in memory; `what` names them in errors.
absl::StatusOr<PolarScan> DecodeMulRanPng(const std::string& png_bytes, int64_t timestamp_us,
                                          const std::string& what);

}  // namespace radarplace::radar
