// Wire scans → the model's input images.
//
// Polar scans are validated field by field and converted server-side with the
// Oxford-SDK conversion (lib/radar/cartesian.h) at the model's geometry. Building a
// conversion table costs far more than converting one scan, so tables are cached per
// scan geometry (azimuth count, bins used, range resolution, first angle and step).
// Only the bins the model's image can reach are read, so a client may crop scans to
// ModelInfo.bins_needed_oxford. Cartesian images are checked against the model's
// width and resolution and decoded from uint8 or float32.
//
// Thread-safe: Decode may be called concurrently; the cache has its own lock.
#pragma once

#include <string>

#include "absl/status/status.h"
#include "lib/radar/cartesian.h"
#include "lib/radar/cartesian_cache.h"
#include "radarplace/v1/scan.pb.h"

namespace radarplace::server {

// Limits on what a polar scan may declare (the .proto documents the same ranges).
inline constexpr int kMaxAzimuths = 4096;
inline constexpr int kMaxBins = 8192;
// Range resolution accepted, metres per bin (Oxford 0.0432, MulRan 0.0595).
inline constexpr double kMinRangeResolutionM = 1e-3;
inline constexpr double kMaxRangeResolutionM = 100;
// azimuths_rad must be evenly spaced: every step within this fraction of the mean step
// (the conversion assumes one step, as the Oxford SDK does).
inline constexpr double kAzimuthSpacingTolerance = 0.05;

class ScanDecoder {
 public:
  // Images are width × width at metres_per_pixel.
  ScanDecoder(int width, double metres_per_pixel, size_t max_cached_tables = 16);

  int width() const { return tables_.geometry().width; }
  double metres_per_pixel() const { return tables_.geometry().metres_per_pixel; }
  // Range bins the conversion reads at `range_resolution_m`.
  int BinsNeeded(double range_resolution_m) const;

  // Writes width² floats in [0, 1] to `out`. INVALID_ARGUMENT names `field` (e.g.
  // "scans[2]") and the bad member, with expected and actual values.
  absl::Status Decode(const v1::Scan& scan, const std::string& field, float* out) const;
  // The scan's timestamp (polar or Cartesian), 0 when unset.
  static int64_t Timestamp(const v1::Scan& scan);

  size_t cached_tables() const;

 private:
  absl::Status DecodePolar(const v1::PolarScan& scan, const std::string& field, float* out) const;
  absl::Status DecodeCartesian(const v1::CartesianImage& image, const std::string& field,
                               float* out) const;

  // The model's image geometry lives in the cache (tables_.geometry()). Thread-safe itself.
  mutable radar::PolarToCartesianCache tables_;
};

}  // namespace radarplace::server
