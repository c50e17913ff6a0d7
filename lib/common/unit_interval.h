// A uniform double in [0, 1) from one 64-bit random draw: its top 53 bits, scaled by
// 2^-53. Exact and the same on every platform, where std:: distributions are not
// specified bit for bit; so whatever is drawn with it (simulated worlds, training
// batches, augmentations) is reproducible from its seed anywhere.
#pragma once

#include <cstdint>

namespace radarplace {

inline double UnitInterval(uint64_t bits) {
  return static_cast<double>(bits >> 11) * (1.0 / 9007199254740992.0);
}

}  // namespace radarplace
