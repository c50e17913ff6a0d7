// Any bytes as a wire Scan (what a client sends in EmbedRequest / LocalizeRequest):
// parsed, then validated and converted by the server's decoder. Must never crash, and
// an accepted scan must give pixels in [0, 1].
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <vector>

#include "server/scan_decoder.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const radarplace::server::ScanDecoder decoder(32, 4.0);
  radarplace::v1::Scan scan;
  if (!scan.ParseFromArray(data, static_cast<int>(size))) return 0;
  std::vector<float> image(32 * 32);
  if (decoder.Decode(scan, "scans[0]", image.data()).ok()) {
    for (float v : image) {
      if (!(v >= 0.0f && v <= 1.0f)) std::abort();
    }
  }
  return 0;
}
