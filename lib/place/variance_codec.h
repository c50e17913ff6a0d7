// 8-bit logarithmic codes for family variances, the compact routes' variance encoding.
//
// Code c stands for v(c) = exp(ln f + c·step), f the variance floor and
// step = (ln 2 − ln f) / 255, so the codes span [f, 2], every variance a valid family
// can have (family_bounds.h). Values below f encode as 0: KL floors them at f anyway.
// Bound: for v in [f, 2], |ln v(Encode(v)) − ln v| ≤ step / 2, a relative error of at
// most exp(step / 2) − 1 (2.9 % at f = 1e-6). KL re-ranking reads 1 / v(c) from a
// 256-entry table, so a compact family costs no logarithm or division per dimension.
// Thread-safe (immutable).
#pragma once

#include <array>
#include <cstdint>

namespace radarplace::place {

class VarianceCodec {
 public:
  explicit VarianceCodec(float floor);

  uint8_t Encode(float variance) const;
  float Decode(uint8_t code) const { return decoded_[code]; }
  float Inverse(uint8_t code) const { return inverse_[code]; }
  float floor() const { return floor_; }
  // The stated bound on |v̂ / max(v, f) − 1| for v ≤ 2.
  double max_relative_error() const;

 private:
  float floor_;
  double log_floor_;
  double step_;
  std::array<float, 256> decoded_;
  std::array<float, 256> inverse_;
};

}  // namespace radarplace::place
