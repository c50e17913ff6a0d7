// Lateral search distances in whole pixels of a Cartesian image: one rule for model
// manifests, training options and the query views the embedding service renders.
#pragma once

#include <cmath>
#include <string>

#include "absl/strings/str_cat.h"

namespace radarplace {

// `metres` rounded to pixels of `metres_per_pixel` (> 0).
inline long LateralPixels(double metres, double metres_per_pixel) {
  return std::lround(metres / metres_per_pixel);
}

// The largest sideways move of a W-pixel image that keeps its centre in view.
inline int MaxLateralPixels(int width) { return (width - 1) / 2; }

// 0 (no lateral search), or a finite distance that rounds to 1..MaxLateralPixels(width).
inline bool ValidLateralDistance(double metres, int width, double metres_per_pixel) {
  if (metres == 0) return true;
  if (!(metres > 0) || !std::isfinite(metres) || !(metres_per_pixel > 0)) return false;
  const long px = LateralPixels(metres, metres_per_pixel);
  return px >= 1 && px <= MaxLateralPixels(width);
}

// What ValidLateralDistance accepts, for error messages: "expected 0 or 1..63 pixels of
// 1 m (1..63 m) on a 128-pixel image, got 0.3 m (0 pixels)".
inline std::string LateralDistanceError(double metres, int width, double metres_per_pixel) {
  const int most = MaxLateralPixels(width);
  return absl::StrCat("expected 0 or 1..", most, " pixels of ", metres_per_pixel, " m (",
                      metres_per_pixel, "..", most * metres_per_pixel, " m) on a ", width,
                      "-pixel image, got ", metres, " m",
                      metres_per_pixel > 0 && std::isfinite(metres)
                          ? absl::StrCat(" (", LateralPixels(metres, metres_per_pixel), " pixels)")
                          : "");
}

}  // namespace radarplace
