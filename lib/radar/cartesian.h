// Polar → Cartesian conversion, identical to the Oxford SDK's radar_polar_to_cartesian.
//
// The image is W×W, `metres_per_pixel` per pixel, sensor at the centre, row 0 = +x
// (ahead), column W-1 = +y (right). For pixel (row i, col j) with the SDK's coords
// c_k = -m + k·res (m = (W/2 − 0.5)·res for even W, ⌊W/2⌋·res for odd):
//   x = −c_i, y = c_j, r = √(x²+y²), θ = atan2(y, x) mapped to [0, 2π)
//   u = (r − res_r/2)/res_r clipped at 0,  v = (θ − θ0)/Δθ + 1 over the scan with one
//   wrapped row added at each end; bilinear interpolation, 0 outside.
// Output values are power/255 in [0, 1] as float.
// Like cv2.remap, sample coordinates are rounded to 1/32 pixel and the arithmetic is
// float32 in the SDK's order, so results equal the SDK's to float rounding. (As in the
// SDK, an odd W's centre pixel has x = −0.0, so atan2 gives θ = π there.)
//
// The remap table is computed once per (geometry, A, B, range resolution, θ0, Δθ);
// converting a scan is then one table walk. Thread-safe: Convert is const.
#pragma once

#include <cstdint>
#include <vector>

#include "absl/status/status.h"
#include "lib/radar/polar_scan.h"

namespace radarplace::radar {

struct CartesianGeometry {
  int width = 256;                  // W, pixels per side
  double metres_per_pixel = 0.5;    // paper: 0.5 m
  // Bins beyond this are never sampled: ceil(radius of the image corner / res) + 1.
  int BinsNeeded(double range_resolution_m) const;
  // The SDK's pixel-centre coordinate of the outermost pixel: (W/2 − 0.5)·mpp for even
  // W, ⌊W/2⌋·mpp for odd W. Pixel k's coordinate is −m + k·2m/(W−1).
  double HalfExtentM() const;
};

class PolarToCartesian {
 public:
  // Tables for scans of `num_azimuths` × `num_bins` whose azimuths start at
  // `first_azimuth_rad` and step by `azimuth_step_rad` (the SDK takes these from the scan).
  PolarToCartesian(const CartesianGeometry& geometry, int num_azimuths, int num_bins,
                   double range_resolution_m, double first_azimuth_rad = 0.0,
                   double azimuth_step_rad = -1.0 /* -1: 2π/A */);
  // Tables for scans shaped like `scan`, with θ0 and Δθ taken from its first two
  // azimuths exactly as the SDK does (float32 angles, Δθ = θ1 − θ0).
  static PolarToCartesian ForScan(const CartesianGeometry& geometry, const PolarScan& scan);

  const CartesianGeometry& geometry() const { return geometry_; }
  int num_azimuths() const { return num_azimuths_; }
  int num_bins() const { return num_bins_; }

  // OK when `scan` has num_azimuths() rows; a scan with fewer bins than num_bins() is
  // accepted (the missing bins read as 0, which is what the SDK's zero border gives).
  absl::Status CheckCompatible(const PolarScan& scan) const;

  // Writes W×W floats (row-major) into `out`. `power` is A×B row-major; rows
  // may have more bins than num_bins (row_stride ≥ num_bins).
  void Convert(const uint8_t* power, int row_stride, float* out) const;
  // Precondition: CheckCompatible(scan) is OK (a wrong azimuth count aborts).
  void Convert(const PolarScan& scan, float* out) const;
  std::vector<float> Convert(const PolarScan& scan) const;

 private:
  struct Tap {  // bilinear sample: rows (top, bottom), columns (left, right), weights
    int32_t row[2];
    int32_t col[2];
    float weight[4];  // top-left, top-right, bottom-left, bottom-right; 0 outside the scan
  };
  void ConvertShortRows(const PolarScan& scan, float* out) const;

  CartesianGeometry geometry_;
  int num_azimuths_;
  int num_bins_;
  std::vector<Tap> taps_;  // W×W
};

}  // namespace radarplace::radar
