// Tiny hand-made Oxford forays for training tests: a vehicle drives straight along a
// strip of point reflectors at 4 m/s, one scan every 0.25 s.
#pragma once

#include <string>
#include <vector>

namespace radarplace::train::testing_util {

// Writes DIR/radar.timestamps and DIR/radar/<ts>.png for `timestamps_s` (seconds from
// the start); the vehicle is at x = 4·t metres. Scans are `azimuths` × `bins`.
void WriteTinyForay(const std::string& dir, const std::vector<double>& timestamps_s,
                    int azimuths = 64, int bins = 560, unsigned seed = 1);

// Evenly spaced times: n scans, `period_s` apart.
std::vector<double> EvenTimes(int n, double period_s = 0.25);

}  // namespace radarplace::train::testing_util
