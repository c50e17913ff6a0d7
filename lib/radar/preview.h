// A picture of one scan for people: the polar scan (azimuth down, range across) next to
// its Cartesian image (ahead up, right to the right), as one 8-bit grey PNG.
#pragma once

#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "lib/radar/cartesian.h"
#include "lib/radar/polar_scan.h"

namespace radarplace::radar {

struct PreviewImage {
  int rows = 0;
  int cols = 0;
  std::vector<uint8_t> pixels;  // rows × cols grey
};

// Left: the full polar scan resized to W × W; right: the SDK's Cartesian image for
// `geometry`; a 2-pixel white rule between them. Each panel is contrast-stretched
// (its 99.5th percentile maps to white) because raw radar power is mostly dark.
// Errors: an invalid scan.
absl::StatusOr<PreviewImage> RenderScanPreview(const PolarScan& scan,
                                               const CartesianGeometry& geometry);

// RenderScanPreview, written to `path` as PNG (atomically).
absl::Status WriteScanPreview(const PolarScan& scan, const CartesianGeometry& geometry,
                              const std::string& path);

}  // namespace radarplace::radar
