// Any bytes as a MulRan polar PNG (range bins × azimuths). Must never crash.
#include <cstddef>
#include <cstdint>
#include <string>

#include "lib/radar/mulran_png.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  auto scan = radarplace::radar::DecodeMulRanPng(bytes, 1, "fuzz.png");
  if (scan.ok()) (void)scan->Validate();
  return 0;
}
