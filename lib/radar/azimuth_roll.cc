#include "lib/radar/azimuth_roll.h"

#include <algorithm>

namespace radarplace::radar {

void RollAzimuthRows(uint8_t* power, int num_azimuths, int num_bins, int r) {
  if (num_azimuths <= 0 || num_bins <= 0) return;
  const int shift = ((r % num_azimuths) + num_azimuths) % num_azimuths;
  if (shift == 0) return;
  // Row a ← row (a − shift): rotate the byte range right by `shift` rows.
  uint8_t* begin = power;
  uint8_t* end = power + static_cast<size_t>(num_azimuths) * num_bins;
  std::rotate(begin, begin + static_cast<size_t>(num_azimuths - shift) * num_bins, end);
}

PolarScan RollAzimuths(const PolarScan& scan, int r) {
  PolarScan rolled = scan;
  RollAzimuthRows(rolled.power.data(), rolled.num_azimuths(), rolled.num_bins, r);
  return rolled;
}

}  // namespace radarplace::radar
