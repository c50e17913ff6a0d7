// Turning a Cartesian radar image by quarter turns about the sensor. On the Oxford SDK's
// grid (pixel centres symmetric about the image centre) a quarter turn of the image is
// exactly the image of the scene turned by 90°, so a scan can be tried at the headings
// 0°, 90°, 180°, 270° without going back to polar. Torch-free.
#pragma once

namespace radarplace::radar {

// Writes `in` (W×W, row 0 ahead) turned clockwise by `quarters` × 90° into `out`
// (distinct buffers). quarters is taken mod 4; 0 copies.
void TurnQuarters(const float* in, int w, int quarters, float* out);

}  // namespace radarplace::radar
