#include "lib/radar/scan_cache.h"

#include <algorithm>
#include <utility>

namespace radarplace::radar {

PolarScan CropBins(const PolarScan& scan, int bins) {
  if (bins <= 0 || bins >= scan.num_bins) return scan;
  PolarScan out;
  out.timestamp_us = scan.timestamp_us;
  out.azimuth_timestamps_us = scan.azimuth_timestamps_us;
  out.azimuths_rad = scan.azimuths_rad;
  out.valid = scan.valid;
  out.range_resolution_m = scan.range_resolution_m;
  out.num_bins = bins;
  const int rows = scan.num_azimuths();
  out.power.resize(static_cast<size_t>(rows) * bins);
  for (int a = 0; a < rows; ++a) std::copy(scan.row(a), scan.row(a) + bins, out.row(a));
  return out;
}

size_t CroppedScanCache::ScanBytes(const PolarScan& scan) {
  return sizeof(PolarScan) + scan.power.size() +
         scan.azimuth_timestamps_us.size() * sizeof(int64_t) +
         scan.azimuths_rad.size() * sizeof(double) + scan.valid.size();
}

CroppedScanCache::CroppedScanCache(std::shared_ptr<const Foray> foray,
                                   const CartesianGeometry& geometry, size_t byte_budget)
    : CroppedScanCache(foray, geometry.BinsNeeded(foray->range_resolution_m()), byte_budget) {}

CroppedScanCache::CroppedScanCache(std::shared_ptr<const Foray> foray, int bins_kept,
                                   size_t byte_budget)
    : foray_(std::move(foray)), bins_kept_(bins_kept), byte_budget_(byte_budget) {}

absl::StatusOr<std::shared_ptr<const PolarScan>> CroppedScanCache::Get(size_t index) {
  {
    std::unique_lock<std::mutex> lock(mu_);
    for (;;) {
      auto it = entries_.find(index);
      if (it != entries_.end()) {
        ++stats_.hits;
        lru_.splice(lru_.begin(), lru_, it->second.lru_position);
        return it->second.scan;
      }
      if (in_flight_.count(index) == 0) break;
      loaded_.wait(lock);  // another thread is decoding this scan
    }
    in_flight_.insert(index);
    ++stats_.misses;
  }
  // Decode outside the lock: PNG decoding is the slow part and threads overlap it.
  absl::StatusOr<PolarScan> scan = foray_->ReadScan(index);
  std::shared_ptr<const PolarScan> cropped;
  if (scan.ok()) cropped = std::make_shared<const PolarScan>(CropBins(*scan, bins_kept_));
  {
    std::lock_guard<std::mutex> lock(mu_);
    in_flight_.erase(index);
    if (cropped) InsertLocked(index, cropped);
  }
  loaded_.notify_all();
  if (!scan.ok()) return scan.status();
  return cropped;
}

void CroppedScanCache::InsertLocked(size_t index, std::shared_ptr<const PolarScan> scan) {
  const size_t bytes = ScanBytes(*scan);
  if (bytes > byte_budget_) return;  // would evict everything and still not fit
  while (stats_.bytes_held + bytes > byte_budget_ && !lru_.empty()) {
    const size_t victim = lru_.back();
    lru_.pop_back();
    auto it = entries_.find(victim);
    stats_.bytes_held -= it->second.bytes;
    entries_.erase(it);
    ++stats_.evictions;
  }
  lru_.push_front(index);
  entries_[index] = Entry{std::move(scan), bytes, lru_.begin()};
  stats_.bytes_held += bytes;
}

CroppedScanCache::Stats CroppedScanCache::stats() const {
  std::lock_guard<std::mutex> lock(mu_);
  Stats s = stats_;
  s.scans_held = entries_.size();
  return s;
}

}  // namespace radarplace::radar
