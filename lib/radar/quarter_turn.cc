#include "lib/radar/quarter_turn.h"

#include <algorithm>

namespace radarplace::radar {

void TurnQuarters(const float* in, int w, int quarters, float* out) {
  const int q = ((quarters % 4) + 4) % 4;
  for (int r = 0; r < w; ++r) {
    for (int c = 0; c < w; ++c) {
      // The pixel that lands on (r, c) after q clockwise quarter turns.
      int sr = r, sc = c;
      if (q == 1) {
        sr = w - 1 - c;
        sc = r;
      } else if (q == 2) {
        sr = w - 1 - r;
        sc = w - 1 - c;
      } else if (q == 3) {
        sr = c;
        sc = w - 1 - r;
      }
      out[r * w + c] = in[sr * w + sc];
    }
  }
}

}  // namespace radarplace::radar
