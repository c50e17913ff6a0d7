// One sweep of a spinning FMCW radar in polar form: A azimuth rows × B range bins.
//
// This is the in-memory form every reader produces and every consumer (Cartesian
// conversion, Scan Context, the simulator's writer, the wire format) accepts.
// A plain value type; copying it copies the power grid (~1.5 MB for Oxford).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/status.h"

namespace radarplace::radar {

// Oxford Radar RobotCar (Navtech CTS350-X) constants, as the dataset SDK reads them.
inline constexpr int kOxfordAzimuths = 400;
inline constexpr int kOxfordBins = 3768;
inline constexpr int kOxfordMetadataColumns = 11;  // int64 ts, uint16 encoder, uint8 valid
inline constexpr double kOxfordRangeResolutionM = 0.0432;
inline constexpr double kOxfordEncoderSize = 5600.0;  // encoder counts per revolution
// The valid-flag byte the SDK treats as valid (`valid = flag == 255`); any other byte is
// an invalid (interpolated) azimuth. Readers keep the raw byte so writing reproduces it.
inline constexpr uint8_t kValidAzimuth = 255;
// MulRan (Navtech CIR204-H) polar PNGs: 3360 bins over 200 m.
inline constexpr int kMulRanBins = 3360;
inline constexpr double kMulRanRangeResolutionM = 200.0 / 3360.0;  // 0.05952 m

struct PolarScan {
  // Time of the scan as the foray indexes it (radar.timestamps / file name), µs since epoch.
  int64_t timestamp_us = 0;
  // Per azimuth row: capture time (µs), angle (rad, [0, 2π)), and the valid flag byte
  // (kValidAzimuth = valid, as the SDK reads it; write 255, not 1, for a valid row).
  std::vector<int64_t> azimuth_timestamps_us;
  std::vector<double> azimuths_rad;
  std::vector<uint8_t> valid;
  // Row-major power, num_azimuths × num_bins, 0..255 (the SDK divides by 255).
  std::vector<uint8_t> power;
  int num_bins = 0;
  // Metres per range bin; bin j's centre is (j + 0.5) · range_resolution_m.
  double range_resolution_m = kOxfordRangeResolutionM;

  int num_azimuths() const { return static_cast<int>(azimuths_rad.size()); }
  const uint8_t* row(int a) const { return power.data() + static_cast<size_t>(a) * num_bins; }
  uint8_t* row(int a) { return power.data() + static_cast<size_t>(a) * num_bins; }
  uint8_t at(int a, int b) const { return row(a)[b]; }
  bool is_valid(int a) const { return valid[a] == kValidAzimuth; }

  // Checks that every per-azimuth vector has num_azimuths entries, power has A×B,
  // A ≥ 2, B ≥ 1 and the resolution is positive. The message names the field.
  absl::Status Validate() const;
};

// A scan of A azimuths with evenly spaced angles 2π·a/A, all valid, power zero.
PolarScan MakeEmptyScan(int num_azimuths, int num_bins, double range_resolution_m,
                        int64_t timestamp_us = 0);

}  // namespace radarplace::radar
