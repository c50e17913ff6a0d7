// Cartesian images of a fixed scene of point reflectors seen from a moving sensor, for
// the radar-odometry tests: the world as lib/radar/cartesian.h lays it out (row 0
// ahead, last column right), so the motion between two images is known exactly.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

namespace radarplace::testing_util {

struct Reflector {
  double x, y, power;  // world metres, power in (0, 1]
};

// `count` reflectors scattered over a square of side `extent_m` around the origin.
inline std::vector<Reflector> RandomScene(int count, double extent_m, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> pos(-extent_m / 2, extent_m / 2), power(0.3, 1.0);
  std::vector<Reflector> out;
  for (int i = 0; i < count; ++i) out.push_back({pos(rng), pos(rng), power(rng)});
  return out;
}

// The scene from a sensor at (x, y) heading `yaw` (from +x towards +y, i.e. clockwise
// seen from above with y to the right): each reflector a Gaussian blob of σ = 1.2 px.
inline std::vector<float> RenderScene(const std::vector<Reflector>& scene, double x, double y,
                                      double yaw, int width, double metres_per_pixel) {
  std::vector<float> image(static_cast<size_t>(width) * width, 0.0f);
  const double c = 0.5 * (width - 1), sigma = 1.2;
  for (const Reflector& r : scene) {
    const double dx = r.x - x, dy = r.y - y;
    const double ahead = std::cos(yaw) * dx + std::sin(yaw) * dy;
    const double right = -std::sin(yaw) * dx + std::cos(yaw) * dy;
    const double row = c - ahead / metres_per_pixel, col = c + right / metres_per_pixel;
    if (row < -4 || row > width + 3 || col < -4 || col > width + 3) continue;
    for (int i = static_cast<int>(row) - 4; i <= static_cast<int>(row) + 4; ++i) {
      for (int j = static_cast<int>(col) - 4; j <= static_cast<int>(col) + 4; ++j) {
        if (i < 0 || j < 0 || i >= width || j >= width) continue;
        const double d2 = (i - row) * (i - row) + (j - col) * (j - col);
        float& p = image[static_cast<size_t>(i) * width + j];
        p = std::min(1.0f, p + static_cast<float>(r.power * std::exp(-d2 / (2 * sigma * sigma))));
      }
    }
  }
  return image;
}

}  // namespace radarplace::testing_util
