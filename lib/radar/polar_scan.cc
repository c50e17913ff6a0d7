#include "lib/radar/polar_scan.h"

#include <cmath>

#include "absl/strings/str_cat.h"

namespace radarplace::radar {

absl::Status PolarScan::Validate() const {
  const size_t a = azimuths_rad.size();
  if (a < 2) {
    return absl::InvalidArgumentError(
        absl::StrCat("PolarScan: azimuths_rad has ", a, " entries, expected at least 2"));
  }
  if (azimuth_timestamps_us.size() != a) {
    return absl::InvalidArgumentError(absl::StrCat(
        "PolarScan: azimuth_timestamps_us has ", azimuth_timestamps_us.size(),
        " entries, expected ", a, " (one per azimuth)"));
  }
  if (valid.size() != a) {
    return absl::InvalidArgumentError(absl::StrCat("PolarScan: valid has ", valid.size(),
                                                   " entries, expected ", a,
                                                   " (one per azimuth)"));
  }
  if (num_bins < 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("PolarScan: num_bins is ", num_bins, ", expected at least 1"));
  }
  if (power.size() != a * static_cast<size_t>(num_bins)) {
    return absl::InvalidArgumentError(absl::StrCat("PolarScan: power has ", power.size(),
                                                   " bytes, expected ", a, " x ", num_bins,
                                                   " = ", a * num_bins));
  }
  if (!(range_resolution_m > 0) || !std::isfinite(range_resolution_m)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "PolarScan: range_resolution_m is ", range_resolution_m, ", expected > 0"));
  }
  for (size_t i = 0; i < a; ++i) {
    if (!std::isfinite(azimuths_rad[i])) {
      return absl::InvalidArgumentError(
          absl::StrCat("PolarScan: azimuths_rad[", i, "] is ", azimuths_rad[i], ", expected a finite angle"));
    }
  }
  return absl::OkStatus();
}

PolarScan MakeEmptyScan(int num_azimuths, int num_bins, double range_resolution_m,
                        int64_t timestamp_us) {
  PolarScan scan;
  scan.timestamp_us = timestamp_us;
  scan.num_bins = num_bins;
  scan.range_resolution_m = range_resolution_m;
  scan.azimuth_timestamps_us.assign(num_azimuths, timestamp_us);
  scan.valid.assign(num_azimuths, kValidAzimuth);
  scan.azimuths_rad.resize(num_azimuths);
  for (int a = 0; a < num_azimuths; ++a) scan.azimuths_rad[a] = 2.0 * M_PI * a / num_azimuths;
  scan.power.assign(static_cast<size_t>(num_azimuths) * num_bins, 0);
  return scan;
}

}  // namespace radarplace::radar
