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

void StreamOdometry::SetGeometry(int width, double metres_per_pixel) {
  if (width == width_ && metres_per_pixel == metres_per_pixel_) return;
  width_ = width;
  metres_per_pixel_ = metres_per_pixel;
  previous_.clear();
}

std::optional<radar::ScanMotion> StreamOdometry::Next(const v1::Scan& scan) {
  if (!has_geometry()) return std::nullopt;
  const size_t pixels = static_cast<size_t>(width_) * static_cast<size_t>(width_);
  std::vector<float> current(pixels);
  if (!decoders_->For(width_, metres_per_pixel_).Decode(scan, "scan", current.data()).ok()) {
    previous_.clear();
    return std::nullopt;
  }
  std::optional<radar::ScanMotion> motion;
  if (previous_.size() == pixels) {
    std::vector<float> before(pixels);
    for (size_t i = 0; i < pixels; ++i) before[i] = previous_[i] * (1.0f / 255.0f);
    motion = radar::ScanOdometry(width_, metres_per_pixel_).Estimate(before.data(), current.data());
  }
  previous_.resize(pixels);
  for (size_t i = 0; i < pixels; ++i) {
    previous_[i] = static_cast<uint8_t>(std::lround(std::clamp(current[i], 0.0f, 1.0f) * 255.0f));
  }
  return motion;
}

}  // namespace radarplace::server
