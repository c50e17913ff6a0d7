#include "server/stream_odometry.h"

#include <algorithm>
#include <cmath>

namespace radarplace::server {

const ScanDecoder& ScanDecoders::For(int width, double metres_per_pixel) {
  std::lock_guard<std::mutex> lock(mu_);
  auto& slot = decoders_[{width, metres_per_pixel}];
  if (!slot) slot = std::make_unique<ScanDecoder>(width, metres_per_pixel);
  return *slot;
}

std::optional<radar::ScanMotion> StreamOdometry::Next(const v1::Scan& scan, int width,
                                                      double metres_per_pixel) {
  if (width < 8 || !(metres_per_pixel > 0)) return std::nullopt;
  const size_t pixels = static_cast<size_t>(width) * static_cast<size_t>(width);
  std::vector<float> current(pixels);
  if (!decoders_->For(width, metres_per_pixel).Decode(scan, "scan", current.data()).ok()) {
    previous_.clear();
    return std::nullopt;
  }
  std::optional<radar::ScanMotion> motion;
  if (previous_.size() == pixels && width_ == width && metres_per_pixel_ == metres_per_pixel) {
    std::vector<float> before(pixels);
    for (size_t i = 0; i < pixels; ++i) before[i] = previous_[i] * (1.0f / 255.0f);
    motion = radar::ScanOdometry(width, metres_per_pixel).Estimate(before.data(), current.data());
  }
  previous_.resize(pixels);
  for (size_t i = 0; i < pixels; ++i) {
    previous_[i] = static_cast<uint8_t>(std::lround(std::clamp(current[i], 0.0f, 1.0f) * 255.0f));
  }
  width_ = width;
  metres_per_pixel_ = metres_per_pixel;
  return motion;
}

}  // namespace radarplace::server
