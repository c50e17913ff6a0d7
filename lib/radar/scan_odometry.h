// Radar odometry from two consecutive Cartesian scans: how far the vehicle drove and
// how much it turned between them, for vehicles that send no odometry of their own.
//
// The static world seen from a moving sensor is the previous image turned by the yaw
// change and shifted by the translation. The estimator tries a fan of yaw changes
// (rotating the current image about the sensor), phase-correlates each with the
// previous image (Hann-windowed, so the image border is not the strongest "feature"),
// keeps the yaw with the sharpest correlation peak, refines it by a parabola through
// the peak heights of its neighbours, and reads the translation at the refined yaw.
//
// The peak height (`response`, in [0, 1]: 1 for identical images) says how much of the
// scene moved rigidly. Scans that share little (a sensor blinded, an empty field, a
// scan from elsewhere) give a flat correlation and no estimate. A road whose scene is
// the same all along it (a tunnel, an empty straight) can still give a confident but
// short translation: consumers should mix the estimate with a motion prior rather than
// trust it alone (the sequence filter does).
//
// Thread-compatible; Estimate is const and allocates its own scratch.
#pragma once

#include <optional>

namespace radarplace::radar {

struct ScanMotion {
  double forward_m = 0;   // translation along the previous scan's +x (ahead)
  double right_m = 0;     // translation along its +y (right)
  double distance_m = 0;  // hypot(forward_m, right_m)
  double yaw_change_rad = 0;  // heading change, positive turning right (clockwise from above)
  double response = 0;    // phase-correlation peak at the chosen yaw, in [0, 1]
};

struct ScanOdometryOptions {
  double max_yaw_change_rad = 0.44;   // the fan of yaw changes tried: ±25°
  double yaw_step_rad = 0.0585;       // ≈ 3.4° between tried yaws (then refined)
  double min_response = 0.04;         // a flatter correlation peak gives no estimate
  double max_shift_share = 0.25;      // translations beyond this share of the width are refused
};

class ScanOdometry {
 public:
  // Images are width × width floats, row 0 ahead, column width−1 right, sensor at the
  // centre, `metres_per_pixel` apart (the layout of lib/radar/cartesian.h).
  ScanOdometry(int width, double metres_per_pixel, const ScanOdometryOptions& options = {});

  int width() const { return width_; }
  double metres_per_pixel() const { return metres_per_pixel_; }

  // The motion from `previous` to `current`; nullopt when the correlation is too flat
  // or the translation is beyond max_shift_share of the image.
  std::optional<ScanMotion> Estimate(const float* previous, const float* current) const;

 private:
  int width_;
  double metres_per_pixel_;
  ScanOdometryOptions options_;
};

}  // namespace radarplace::radar
