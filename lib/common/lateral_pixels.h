// Lateral search distances in whole pixels of a Cartesian image: one rule for model
// manifests, training options and the query views the embedding service renders.
#pragma once

#include <cmath>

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

}  // namespace radarplace
