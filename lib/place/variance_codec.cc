#include "lib/place/variance_codec.h"

#include <algorithm>
#include <cmath>

#include "lib/place/family_bounds.h"

namespace radarplace::place {

VarianceCodec::VarianceCodec(float floor)
    : floor_(floor),
      log_floor_(std::log(double(floor))),
      step_(std::max(1e-9, (std::log(double(kMaxVariance)) - std::log(double(floor))) / 255.0)) {
  for (int c = 0; c < 256; ++c) {
    const double v = std::exp(log_floor_ + c * step_);
    decoded_[c] = static_cast<float>(v);
    inverse_[c] = static_cast<float>(1.0 / v);
  }
}

uint8_t VarianceCodec::Encode(float variance) const {
  if (!(variance > floor_)) return 0;  // also NaN: callers validate families first
  const double c = std::round((std::log(double(variance)) - log_floor_) / step_);
  return static_cast<uint8_t>(std::clamp(c, 0.0, 255.0));
}

double VarianceCodec::max_relative_error() const { return std::exp(step_ / 2) - 1; }

}  // namespace radarplace::place
