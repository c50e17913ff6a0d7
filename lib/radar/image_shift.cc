#include "lib/radar/image_shift.h"

#include <algorithm>
#include <vector>

namespace radarplace::radar {

void ShiftImage(const float* in, int w, int dx, int dy, float* out) {
  if (dx == 0 && dy == 0) {
    if (in != out) std::copy(in, in + static_cast<size_t>(w) * w, out);
    return;
  }
  std::vector<float> shifted(static_cast<size_t>(w) * w, 0.f);
  for (int r = 0; r < w; ++r) {
    const int from_r = r - dy;
    if (from_r < 0 || from_r >= w) continue;
    for (int c = 0; c < w; ++c) {
      const int from_c = c - dx;
      if (from_c >= 0 && from_c < w) shifted[r * w + c] = in[from_r * w + from_c];
    }
  }
  std::copy(shifted.begin(), shifted.end(), out);
}

}  // namespace radarplace::radar
