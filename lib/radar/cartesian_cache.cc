#include "lib/radar/cartesian_cache.h"

#include <utility>

namespace radarplace::radar {

PolarToCartesianCache::PolarToCartesianCache(const CartesianGeometry& geometry,
                                             size_t max_tables)
    : geometry_(geometry), max_tables_(max_tables == 0 ? 1 : max_tables) {}

std::shared_ptr<const PolarToCartesian> PolarToCartesianCache::Tables(const PolarScan& scan) {
  const bool has_two = scan.num_azimuths() >= 2;
  const Key key{scan.num_azimuths(), scan.num_bins, static_cast<float>(scan.range_resolution_m),
                has_two ? static_cast<float>(scan.azimuths_rad[0]) : 0.0f,
                has_two ? static_cast<float>(scan.azimuths_rad[1]) : 0.0f};
  {
    std::lock_guard<std::mutex> lock(mu_);
    for (auto it = tables_.begin(); it != tables_.end(); ++it) {
      if (it->first == key) {
        tables_.splice(tables_.begin(), tables_, it);
        return tables_.front().second;
      }
    }
  }
  // Built outside the lock (milliseconds); a racing duplicate is harmless.
  auto tables = std::make_shared<const PolarToCartesian>(PolarToCartesian::ForScan(geometry_, scan));
  std::lock_guard<std::mutex> lock(mu_);
  ++built_;
  tables_.emplace_front(key, tables);
  while (tables_.size() > max_tables_) tables_.pop_back();
  return tables;
}

absl::Status PolarToCartesianCache::Convert(const PolarScan& scan, float* out) {
  if (absl::Status valid = scan.Validate(); !valid.ok()) return valid;
  Tables(scan)->Convert(scan, out);
  return absl::OkStatus();
}

size_t PolarToCartesianCache::tables_built() const {
  std::lock_guard<std::mutex> lock(mu_);
  return built_;
}

}  // namespace radarplace::radar
