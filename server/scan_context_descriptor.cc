#include "server/scan_context_descriptor.h"

#include <cmath>

#include "absl/strings/str_cat.h"

namespace radarplace::server {

absl::StatusOr<v1::ScanContextDescriptor> DescribePolarScan(
    const v1::PolarScan& scan, const baseline::ScanContextOptions& options) {
  const int azimuths = static_cast<int>(scan.num_azimuths());
  const int bins = static_cast<int>(scan.num_bins());
  if (scan.power().size() != static_cast<size_t>(azimuths) * static_cast<size_t>(bins)) {
    return absl::InvalidArgumentError(absl::StrCat("power: expected ", azimuths, " × ", bins,
                                                   " bytes, got ", scan.power().size()));
  }
  baseline::PolarPower grid;
  grid.power = reinterpret_cast<const uint8_t*>(scan.power().data());
  grid.azimuths = azimuths;
  grid.bins = bins;
  grid.range_resolution_m = scan.range_resolution_m();
  auto sc = baseline::MakeScanContext(grid, options);
  if (!sc.ok()) return sc.status();
  v1::ScanContextDescriptor out;
  out.set_rings(static_cast<uint32_t>(options.rings));
  out.set_sectors(static_cast<uint32_t>(options.sectors));
  out.set_max_range_m(options.max_range_m);
  out.set_cells(baseline::ScanContextCellBytes(*sc));
  return out;
}

absl::Status CheckScanContext(const v1::ScanContextDescriptor& d, const std::string& field) {
  if (d.rings() < 1 || d.rings() > 1024 || d.sectors() < 1 || d.sectors() > 1024) {
    return absl::InvalidArgumentError(absl::StrCat(field, ".rings/sectors: expected 1..1024, got ",
                                                   d.rings(), " × ", d.sectors()));
  }
  if (static_cast<size_t>(d.rings()) * d.sectors() > kMaxScanContextCells) {
    return absl::InvalidArgumentError(absl::StrCat(field, ".rings/sectors: ", d.rings(), " × ",
                                                   d.sectors(), " cells, at most ",
                                                   kMaxScanContextCells));
  }
  if (d.cells().size() != static_cast<size_t>(d.rings()) * d.sectors()) {
    return absl::InvalidArgumentError(absl::StrCat(field, ".cells: expected ", d.rings(), " × ",
                                                   d.sectors(), " bytes, got ", d.cells().size()));
  }
  if (!std::isfinite(d.max_range_m()) || !(d.max_range_m() > 0)) {
    return absl::InvalidArgumentError(
        absl::StrCat(field, ".max_range_m: expected metres > 0, got ", d.max_range_m()));
  }
  return absl::OkStatus();
}

absl::StatusOr<baseline::ScanContext> DecodeScanContext(const v1::ScanContextDescriptor& d) {
  return baseline::ScanContextFromCellBytes(static_cast<int>(d.rings()),
                                            static_cast<int>(d.sectors()), d.cells());
}

bool ComparableScanContexts(const v1::ScanContextDescriptor& a,
                            const v1::ScanContextDescriptor& b) {
  return a.rings() == b.rings() && a.sectors() == b.sectors() &&
         std::abs(a.max_range_m() - b.max_range_m()) <= 1e-6 * std::max(1.0, a.max_range_m());
}

}  // namespace radarplace::server
