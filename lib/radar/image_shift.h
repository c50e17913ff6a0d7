// Moving a Cartesian radar image sideways or along track by whole pixels: how a scan
// would look from a sensor that many pixels away, to first order (what the shift
// uncovers was not seen and reads as no return). Training shifts positives this way so
// the embedding tolerates a lane's offset; queries are searched at shifted views.
// Torch-free.
#pragma once

namespace radarplace::radar {

// Writes `in` (W×W, row-major) moved by (dx, dy) pixels into `out`: content at (r, c)
// goes to (r + dy, c + dx), and what enters from outside is 0. `in` and `out` may be
// the same buffer.
void ShiftImage(const float* in, int w, int dx, int dy, float* out);

// In place.
inline void ShiftImage(float* image, int w, int dx, int dy) { ShiftImage(image, w, dx, dy, image); }

}  // namespace radarplace::radar
