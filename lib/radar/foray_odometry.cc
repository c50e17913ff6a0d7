#include "lib/radar/foray_odometry.h"

#include <algorithm>
#include <cstdint>

#include "lib/common/parallel_for.h"
#include "lib/radar/cartesian_cache.h"

namespace radarplace::radar {

absl::StatusOr<std::vector<std::optional<ScanMotion>>> ForayOdometry(
    const Foray& foray, const CartesianGeometry& geometry, const ScanOdometryOptions& options,
    int threads) {
  const int64_t n = static_cast<int64_t>(foray.size());
  const size_t pixels = static_cast<size_t>(geometry.width) * geometry.width;
  PolarToCartesianCache converters(geometry, /*max_tables=*/64);
  const ScanOdometry odometry(geometry.width, geometry.metres_per_pixel, options);
  std::vector<std::optional<ScanMotion>> out(static_cast<size_t>(n));
  // Chunks of consecutive scans, each converted once and paired with its predecessor.
  constexpr int64_t kChunk = 64;
  const int64_t chunks = (n + kChunk - 1) / kChunk;
  absl::Status s = ParallelFor(chunks, std::max(1, threads), [&](int64_t c) -> absl::Status {
    const int64_t first = std::max<int64_t>(0, c * kChunk - 1);
    const int64_t last = std::min(n, (c + 1) * kChunk);
    std::vector<float> previous(pixels), current(pixels);
    for (int64_t i = first; i < last; ++i) {
      auto scan = foray.ReadScan(static_cast<size_t>(i));
      if (!scan.ok()) return scan.status();
      if (absl::Status cs = converters.Convert(*scan, current.data()); !cs.ok()) return cs;
      if (i > first) {  // the chunk's first scan only primes `previous`
        out[static_cast<size_t>(i)] = odometry.Estimate(previous.data(), current.data());
      }
      std::swap(previous, current);
    }
    return absl::OkStatus();
  });
  if (!s.ok()) return s;
  return out;
}

}  // namespace radarplace::radar
