// Conversion tables per scan layout, shared by everything that turns polar scans into
// network inputs (the trainer, evaluation, the embedding server, the vehicle client).
// The SDK takes θ0 and Δθ from each scan's own first two azimuths, so scans whose
// encoder starts differ need different tables; this keeps the few distinct ones
// (bounded, least recently used out). Tables cover only the bins the image reaches, so
// a whole sweep and the same sweep cropped to those bins share one. Thread-safe: Tables
// and Convert may be called from many threads.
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

// What a scan's conversion table depends on besides the image geometry.
struct PolarLayout {
  int num_azimuths = 0;
  int num_bins = 0;  // bins per row of the scan (the row stride)
  double range_resolution_m = 0;
  double first_azimuth_rad = 0;
  double azimuth_step_rad = -1;  // not > 0: 2π/A, for a scan that carries no angles

  // θ0 and Δθ from rows 0 and 1, as the SDK takes them; no angles below two rows.
  static PolarLayout Of(const PolarScan& scan);
};

class PolarToCartesianCache {
 public:
  explicit PolarToCartesianCache(const CartesianGeometry& geometry, size_t max_tables = 16);

  const CartesianGeometry& geometry() const { return geometry_; }
  // Bins of a row the tables read at `range_resolution_m`: min(num_bins, BinsNeeded).
  int BinsUsed(const PolarLayout& layout) const;

  // Tables for scans of `layout`, over BinsUsed(layout) bins; convert a scan with
  // Convert(power, layout.num_bins, out). Built once per distinct (A, bins used, and
  // the float32 resolution, θ0 and θ1 the tables are computed from).
  std::shared_ptr<const PolarToCartesian> Tables(const PolarLayout& layout);
  std::shared_ptr<const PolarToCartesian> Tables(const PolarScan& scan) {
    return Tables(PolarLayout::Of(scan));
  }

  // Writes the W×W Cartesian image of `scan` into `out`: equal to
  // PolarToCartesian::ForScan(geometry, scan).Convert(scan). Errors: an invalid scan.
  absl::Status Convert(const PolarScan& scan, float* out);

  size_t tables_built() const;   // ever built
  size_t tables_cached() const;  // kept now (≤ max_tables)

 private:
  // A, bins used, float32 resolution, θ0, θ1 (θ1 = 0 with `default_step`), default_step.
  using Key = std::tuple<int, int, float, float, float, bool>;
  Key KeyOf(const PolarLayout& layout) const;

  const CartesianGeometry geometry_;
  const size_t max_tables_;
  mutable std::mutex mu_;
  std::list<std::pair<Key, std::shared_ptr<const PolarToCartesian>>> tables_;  // recent first
  size_t built_ = 0;
};

}  // namespace radarplace::radar
