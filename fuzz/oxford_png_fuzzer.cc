// Any bytes as an Oxford polar PNG: decoded, and when they decode, converted to the
// model's Cartesian image as the tools would. Must never crash, hang or leak; errors
// are fine.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "lib/radar/cartesian.h"
#include "lib/radar/oxford_png.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  auto scan = radarplace::radar::DecodeOxfordPng(bytes, 0, "fuzz.png");
  if (!scan.ok() || scan->num_azimuths() < 2 || scan->num_bins < 1) return 0;
  if (!scan->Validate().ok()) return 0;
  radarplace::radar::CartesianGeometry geometry{32, 4.0};
  radarplace::radar::PolarToCartesian converter(geometry, scan->num_azimuths(), scan->num_bins,
                                                scan->range_resolution_m, scan->azimuths_rad[0],
                                                scan->azimuths_rad[1] - scan->azimuths_rad[0]);
  std::vector<float> image(32 * 32);
  converter.Convert(scan->row(0), scan->num_bins, image.data());
  return 0;
}
