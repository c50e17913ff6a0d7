#include "lib/radar/cartesian_cache.h"

#include <algorithm>
#include <utility>

namespace radarplace::radar {

PolarLayout PolarLayout::Of(const PolarScan& scan) {
  PolarLayout layout;
  layout.num_azimuths = scan.num_azimuths();
  layout.num_bins = scan.num_bins;
  layout.range_resolution_m = scan.range_resolution_m;
  if (scan.azimuths_rad.size() >= 2) {
    // The SDK's angles are float32 and Δθ is their difference.
    const float theta0 = static_cast<float>(scan.azimuths_rad[0]);
    const float theta1 = static_cast<float>(scan.azimuths_rad[1]);
    layout.first_azimuth_rad = theta0;
    layout.azimuth_step_rad = static_cast<double>(theta1) - static_cast<double>(theta0);
  }
  return layout;
}

PolarToCartesianCache::PolarToCartesianCache(const CartesianGeometry& geometry,
                                             size_t max_tables)
    : geometry_(geometry), max_tables_(max_tables == 0 ? 1 : max_tables) {}

int PolarToCartesianCache::BinsUsed(const PolarLayout& layout) const {
  return std::min(layout.num_bins, geometry_.BinsNeeded(layout.range_resolution_m));
}

PolarToCartesianCache::Key PolarToCartesianCache::KeyOf(const PolarLayout& layout) const {
  // PolarToCartesian computes in float32 from these very roundings, so equal keys
  // mean equal tables, and double noise below float precision shares a table.
  const bool default_step = !(layout.azimuth_step_rad > 0);
  const float theta0 = static_cast<float>(layout.first_azimuth_rad);
  const float theta1 =
      default_step ? 0.0f : static_cast<float>(layout.first_azimuth_rad + layout.azimuth_step_rad);
  return Key{layout.num_azimuths, BinsUsed(layout), static_cast<float>(layout.range_resolution_m),
             theta0, theta1, default_step};
}

std::shared_ptr<const PolarToCartesian> PolarToCartesianCache::Tables(const PolarLayout& layout) {
  const Key key = KeyOf(layout);
  {
    std::lock_guard<std::mutex> lock(mu_);
    for (auto it = tables_.begin(); it != tables_.end(); ++it) {
      if (it->first == key) {
        tables_.splice(tables_.begin(), tables_, it);
        return tables_.front().second;
      }
    }
  }
  // Built outside the lock (milliseconds) so other layouts keep converting; a thread
  // that loses a race for the same layout uses the winner's tables.
  auto tables = std::make_shared<const PolarToCartesian>(
      geometry_, layout.num_azimuths, std::get<1>(key), layout.range_resolution_m,
      layout.first_azimuth_rad, layout.azimuth_step_rad);
  std::lock_guard<std::mutex> lock(mu_);
  ++built_;
  for (auto it = tables_.begin(); it != tables_.end(); ++it) {
    if (it->first == key) return it->second;  // another thread built it meanwhile
  }
  tables_.emplace_front(key, tables);
  while (tables_.size() > max_tables_) tables_.pop_back();
  return tables;
}

absl::Status PolarToCartesianCache::Convert(const PolarScan& scan, float* out) {
  if (absl::Status valid = scan.Validate(); !valid.ok()) return valid;
  Tables(scan)->Convert(scan.power.data(), scan.num_bins, out);
  return absl::OkStatus();
}

size_t PolarToCartesianCache::tables_built() const {
  std::lock_guard<std::mutex> lock(mu_);
  return built_;
}

size_t PolarToCartesianCache::tables_cached() const {
  std::lock_guard<std::mutex> lock(mu_);
  return tables_.size();
}

}  // namespace radarplace::radar
