// Conversion tables per scan layout. The SDK takes θ0 and Δθ from each scan's own first
// two azimuths, so scans whose encoder starts differ need different tables; this keeps
// the few distinct ones (bounded, least recently used out) and converts any scan with
// the right one. Thread-safe: Tables and Convert may be called from many threads.
#pragma once

#include <cstddef>
#include <list>
#include <memory>
#include <mutex>
#include <tuple>

#include "absl/status/status.h"
#include "lib/radar/cartesian.h"
#include "lib/radar/polar_scan.h"

namespace radarplace::radar {

class PolarToCartesianCache {
 public:
  explicit PolarToCartesianCache(const CartesianGeometry& geometry, size_t max_tables = 16);

  const CartesianGeometry& geometry() const { return geometry_; }

  // Tables equal to PolarToCartesian::ForScan(geometry, scan), built at most once per
  // (A, B, float resolution, float θ0, float θ1). `scan` needs ≥ 2 azimuths.
  std::shared_ptr<const PolarToCartesian> Tables(const PolarScan& scan);

  // Writes the W×W Cartesian image of `scan` into `out`. Errors: an invalid scan.
  absl::Status Convert(const PolarScan& scan, float* out);

  size_t tables_built() const;

 private:
  using Key = std::tuple<int, int, float, float, float>;
  const CartesianGeometry geometry_;
  const size_t max_tables_;
  mutable std::mutex mu_;
  std::list<std::pair<Key, std::shared_ptr<const PolarToCartesian>>> tables_;  // recent first
  size_t built_ = 0;
};

}  // namespace radarplace::radar
