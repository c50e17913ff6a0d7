// Background preparation of training batches: decode each scan's PNG, crop it to the
// range bins the Cartesian image needs, roll its azimuth rows (the paper's rotation,
// in the polar domain) and remap it to the W×W Cartesian image.
//
// Batch k's plan comes from the sampler seeded by (seed, k) alone, so the images a step
// sees do not depend on thread timing, and a resumed run sees what an uninterrupted one
// would. Worker threads run at most `capacity` steps ahead of the consumer (a bounded
// prefetch queue), so memory stays at capacity × 2m × W² floats.
//
// Thread-safety: Next() from one consumer thread; the workers are internal.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "absl/status/statusor.h"
#include "lib/radar/cartesian.h"
#include "lib/radar/cartesian_cache.h"
#include "lib/radar/foray.h"
#include "lib/radar/scan_cache.h"
#include "lib/train/batch_sampler.h"
#include "lib/train/condition_augment.h"

namespace radarplace::train {

struct PreparedBatch {
  int64_t step = 0;
  BatchPlan plan;
  int count = 0;              // images: 2m (anchors then positives)
  std::vector<float> images;  // count × W × W, row-major, values in [0, 1]
};

// The per-step sampler seed (a SplitMix64 mix of seed and step).
uint64_t StepSeed(uint64_t seed, int64_t step);

// Renders single images; shared by the loader and by tools that need the exact
// training-time image of a scan. Thread-safe.
class ImageRenderer {
 public:
  // Real forays' encoders start at slightly different counts from scan to scan, so
  // tables are bounded (least recently used out) rather than one per start ever seen.
  explicit ImageRenderer(radar::CartesianGeometry geometry) : tables_(geometry, /*max_tables=*/32) {}
  const radar::CartesianGeometry& geometry() const { return tables_.geometry(); }
  // Writes W×W floats of `scan` rolled by `roll` rows into `out`.
  absl::Status Render(const radar::PolarScan& scan, int roll, float* out);

 private:
  radar::PolarToCartesianCache tables_;
};

class BatchLoader {
 public:
  // Prepares steps [first_step, end_step). `sampler` must outlive the loader. Decoded
  // scans, cropped to the bins the geometry reaches, are kept in per-foray LRU caches
  // sharing cache_bytes in proportion to the forays' scan counts (PNG decoding
  // dominates otherwise).
  BatchLoader(const std::vector<radar::Foray>& forays, const BatchSampler& sampler,
              radar::CartesianGeometry geometry, uint64_t seed, int64_t first_step,
              int64_t end_step, int threads, int capacity, size_t cache_bytes = 0,
              ConditionAugmentOptions augment = {});
  ~BatchLoader();
  BatchLoader(const BatchLoader&) = delete;
  BatchLoader& operator=(const BatchLoader&) = delete;

  // The next step's batch, in step order; blocks until it is ready. Errors: a scan that
  // cannot be read (naming its file); OutOfRange after the last step.
  absl::StatusOr<PreparedBatch> Next();
  // Seconds Next() spent waiting for workers so far (0 when prefetching keeps up).
  double wait_seconds() const { return wait_seconds_; }
  // The scan caches' counters, summed over the forays.
  radar::CroppedScanCache::Stats cache_stats() const;

 private:
  void Work();
  absl::StatusOr<PreparedBatch> Prepare(int64_t step);

  std::vector<std::unique_ptr<radar::CroppedScanCache>> caches_;
  const BatchSampler& sampler_;
  const ConditionAugmentOptions augment_;
  ImageRenderer renderer_;
  const uint64_t seed_;
  const int64_t end_step_;
  const int capacity_;

  std::mutex mu_;
  std::condition_variable ready_cv_;
  std::condition_variable space_cv_;
  int64_t next_step_;      // next step a worker will take
  int64_t consumed_step_;  // next step Next() returns
  bool stop_ = false;
  std::map<int64_t, absl::StatusOr<PreparedBatch>> ready_;
  std::vector<std::thread> workers_;
  double wait_seconds_ = 0;
};

}  // namespace radarplace::train
