// Polar → Cartesian conversion, identical to the Oxford SDK's radar_polar_to_cartesian.
//
// The image is W×W, `metres_per_pixel` per pixel, sensor at the centre, row 0 = +x
// (ahead), column W-1 = +y (right). For pixel (row i, col j) with the SDK's coords
// c_k = -m + k·res (m = (W/2 − 0.5)·res for even W, ⌊W/2⌋·res for odd):
//   x = −c_i, y = c_j, r = √(x²+y²), θ = atan2(y, x) mapped to [0, 2π)
//   u = (r − res_r/2)/res_r clipped at 0,  v = (θ − θ0)/Δθ + 1 over the scan with one
//   wrapped row added at each end; bilinear interpolation, 0 outside.
// Output values are power/255 in [0, 1] as float.
//
// The remap table is computed once per (geometry, A, B, range resolution, θ0, Δθ);
// converting a scan is then one table walk. Thread-safe: Convert is const.
#pragma once

#include <cstdint>
#include <vector>

#include "lib/radar/polar_scan.h"

namespace radarplace::radar {

struct CartesianGeometry {
  int width = 256;                  // W, pixels per side
  double metres_per_pixel = 0.5;    // paper: 0.5 m
  // Bins beyond this are never sampled: ceil(radius of the image corner / res) + 1.
  int BinsNeeded(double range_resolution_m) const;
};

class PolarToCartesian {
 public:
  // Tables for scans of `num_azimuths` × `num_bins` whose azimuths start at
  // `first_azimuth_rad` and step by `azimuth_step_rad` (the SDK takes these from the scan).
  PolarToCartesian(const CartesianGeometry& geometry, int num_azimuths, int num_bins,
                   double range_resolution_m, double first_azimuth_rad = 0.0,
                   double azimuth_step_rad = -1.0 /* -1: 2π/A */);

  const CartesianGeometry& geometry() const { return geometry_; }
  int num_azimuths() const { return num_azimuths_; }
  int num_bins() const { return num_bins_; }

  // Writes W×W floats (row-major) into `out`. `power` is A×B row-major; rows
  // may have more bins than num_bins (row_stride ≥ num_bins).
  void Convert(const uint8_t* power, int row_stride, float* out) const;
  void Convert(const PolarScan& scan, float* out) const;
  std::vector<float> Convert(const PolarScan& scan) const;

 private:
  struct Tap {  // bilinear sample: 4 source offsets and weights
    int32_t offset[4];
    float weight[4];
  };
  CartesianGeometry geometry_;
  int num_azimuths_;
  int num_bins_;
  std::vector<Tap> taps_;  // W×W
  std::vector<uint8_t> inside_;  // pixels with any tap inside the scan
};

}  // namespace radarplace::radar
