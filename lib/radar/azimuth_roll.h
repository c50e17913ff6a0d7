// The paper's rotation R(x, r): a cylindrical shift of the azimuth rows of a polar scan.
// Row a of the result is row (a − r) mod A of the input, so content moves to later
// azimuths (a rotation by +r·2π/A); angles, timestamps and valid flags stay with
// their row positions, i.e. the sensor frame is unchanged and the world turns.
// In the Cartesian image (ahead up, right to the right, see cartesian.h) a roll by +A/4
// rotates the image 90° clockwise (tested in tests/radar/azimuth_roll_test.cc).
#pragma once

#include "lib/radar/polar_scan.h"

namespace radarplace::radar {

PolarScan RollAzimuths(const PolarScan& scan, int r);
// In place on an A×B row-major power grid.
void RollAzimuthRows(uint8_t* power, int num_azimuths, int num_bins, int r);

}  // namespace radarplace::radar
