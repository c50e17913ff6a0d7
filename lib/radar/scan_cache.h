// A bounded cache of what the model consumes from a foray: decoded polar scans cropped
// to the range bins a Cartesian geometry samples (CartesianGeometry::BinsNeeded), so a
// 10,000-scan foray is read from disk lazily and held in memory only up to a budget.
//
// Eviction is least-recently-used by bytes. Scans are handed out as shared pointers:
// an evicted scan stays alive for as long as a caller holds it.
// Thread-safe: Get may be called from many loader threads at once; a scan being
// decoded by one thread is waited for, not decoded twice.
#pragma once

#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <list>
#include <memory>
#include <mutex>
#include <set>
#include <unordered_map>

#include "absl/status/statusor.h"
#include "lib/radar/cartesian.h"
#include "lib/radar/foray.h"
#include "lib/radar/polar_scan.h"

namespace radarplace::radar {

// Keeps the first `bins` range bins of `scan` (all of them if it has fewer); metadata
// (timestamps, angles, flags, resolution) is kept unchanged.
PolarScan CropBins(const PolarScan& scan, int bins);

class CroppedScanCache {
 public:
  struct Stats {
    int64_t hits = 0;
    int64_t misses = 0;     // decodes from disk
    int64_t evictions = 0;
    size_t bytes_held = 0;
    size_t scans_held = 0;

    // Share of lookups served from memory; 0 before any lookup.
    double HitRate() const {
      return hits + misses == 0 ? 0.0 : static_cast<double>(hits) / static_cast<double>(hits + misses);
    }
    Stats& operator+=(const Stats& other) {
      hits += other.hits;
      misses += other.misses;
      evictions += other.evictions;
      bytes_held += other.bytes_held;
      scans_held += other.scans_held;
      return *this;
    }
  };

  // Crops to geometry.BinsNeeded(foray's range resolution) bins; holds at most
  // `byte_budget` bytes of scans (a single scan larger than the budget is returned
  // but not kept).
  CroppedScanCache(std::shared_ptr<const Foray> foray, const CartesianGeometry& geometry,
                   size_t byte_budget);
  // Crops to `bins_kept` bins (≤ 0: keep every bin).
  CroppedScanCache(std::shared_ptr<const Foray> foray, int bins_kept, size_t byte_budget);

  // Scan `index` of the foray, cropped; decoded on a miss. Errors are the foray's
  // (out of range, unreadable file) and are not cached.
  absl::StatusOr<std::shared_ptr<const PolarScan>> Get(size_t index);

  const Foray& foray() const { return *foray_; }
  int bins_kept() const { return bins_kept_; }
  size_t byte_budget() const { return byte_budget_; }
  Stats stats() const;

  // Bytes a scan of this shape costs in the cache (power grid and per-azimuth vectors).
  static size_t ScanBytes(const PolarScan& scan);

 private:
  struct Entry {
    std::shared_ptr<const PolarScan> scan;
    size_t bytes = 0;
    std::list<size_t>::iterator lru_position;  // into lru_, most recent at the front
  };
  void InsertLocked(size_t index, std::shared_ptr<const PolarScan> scan);

  const std::shared_ptr<const Foray> foray_;
  const int bins_kept_;
  const size_t byte_budget_;

  mutable std::mutex mu_;
  std::condition_variable loaded_;  // signalled when an in-flight decode finishes
  std::unordered_map<size_t, Entry> entries_;
  std::list<size_t> lru_;
  std::set<size_t> in_flight_;
  Stats stats_;
};

}  // namespace radarplace::radar
