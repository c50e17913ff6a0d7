#include "lib/train/batch_loader.h"

#include <algorithm>
#include <chrono>
#include <cstring>

#include "absl/strings/str_cat.h"
#include "lib/radar/azimuth_roll.h"
#include "lib/radar/image_shift.h"

namespace radarplace::train {

uint64_t StepSeed(uint64_t seed, int64_t step) {
  uint64_t z = seed + 0x9e3779b97f4a7c15ull * (static_cast<uint64_t>(step) + 1);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

absl::Status ImageRenderer::Render(const radar::PolarScan& scan, int roll, float* out) {
  if (auto s = scan.Validate(); !s.ok()) return s;
  const int a_count = scan.num_azimuths();
  const int bins = std::min(scan.num_bins, geometry().BinsNeeded(scan.range_resolution_m));
  // Crop to the bins the image can reach, then roll: far cheaper than rolling 3768 bins.
  std::vector<uint8_t> polar(static_cast<size_t>(a_count) * bins);
  for (int a = 0; a < a_count; ++a) std::memcpy(&polar[static_cast<size_t>(a) * bins], scan.row(a), bins);
  const int r = ((roll % a_count) + a_count) % a_count;
  if (r != 0) radar::RollAzimuthRows(polar.data(), a_count, bins, r);
  // The tables read the same `bins` (the cache's BinsUsed) from the original angles:
  // rolling moves the data, not the encoder readings.
  tables_.Tables(scan)->Convert(polar.data(), bins, out);
  return absl::OkStatus();
}

BatchLoader::BatchLoader(const std::vector<radar::Foray>& forays, const BatchSampler& sampler,
                         radar::CartesianGeometry geometry, uint64_t seed, int64_t first_step,
                         int64_t end_step, int threads, int capacity, size_t cache_bytes,
                         ConditionAugmentOptions augment)
    : sampler_(sampler),
      augment_(augment),
      renderer_(geometry),
      seed_(seed),
      end_step_(end_step),
      capacity_(std::max(1, capacity)),
      next_step_(first_step),
      consumed_step_(first_step) {
  size_t total_scans = 0;
  for (const auto& foray : forays) total_scans += foray.size();
  for (const auto& foray : forays) {
    // Sampling is uniform over scans, so each foray gets the share its scans take.
    const double share = total_scans == 0 ? 0.0 : static_cast<double>(foray.size()) / total_scans;
    caches_.push_back(std::make_unique<radar::CroppedScanCache>(
        std::make_shared<const radar::Foray>(foray), geometry,
        static_cast<size_t>(static_cast<double>(cache_bytes) * share)));
  }
  for (int t = 0; t < std::max(1, threads); ++t) workers_.emplace_back([this] { Work(); });
}

radar::CroppedScanCache::Stats BatchLoader::cache_stats() const {
  radar::CroppedScanCache::Stats sum;
  for (const auto& cache : caches_) sum += cache->stats();
  return sum;
}

BatchLoader::~BatchLoader() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
  }
  space_cv_.notify_all();
  ready_cv_.notify_all();
  for (auto& w : workers_) w.join();
}

void BatchLoader::Work() {
  while (true) {
    int64_t step;
    {
      std::unique_lock<std::mutex> lock(mu_);
      space_cv_.wait(lock, [this] {
        return stop_ || next_step_ >= end_step_ || next_step_ < consumed_step_ + capacity_;
      });
      if (stop_ || next_step_ >= end_step_) return;
      step = next_step_++;
    }
    auto batch = Prepare(step);
    {
      std::lock_guard<std::mutex> lock(mu_);
      ready_.emplace(step, std::move(batch));
    }
    ready_cv_.notify_all();
  }
}

absl::StatusOr<PreparedBatch> BatchLoader::Next() {
  std::unique_lock<std::mutex> lock(mu_);
  if (consumed_step_ >= end_step_) {
    return absl::OutOfRangeError(absl::StrCat("no batch after step ", end_step_ - 1));
  }
  const auto start = std::chrono::steady_clock::now();
  ready_cv_.wait(lock, [this] { return ready_.count(consumed_step_) > 0; });
  wait_seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  auto node = ready_.extract(consumed_step_);
  ++consumed_step_;
  lock.unlock();
  space_cv_.notify_all();
  return std::move(node.mapped());
}

absl::StatusOr<PreparedBatch> BatchLoader::Prepare(int64_t step) {
  PreparedBatch batch;
  batch.step = step;
  batch.plan = sampler_.Sample(StepSeed(seed_, step));
  std::vector<ImageSpec> specs = batch.plan.anchors;
  specs.insert(specs.end(), batch.plan.positives.begin(), batch.plan.positives.end());
  batch.count = static_cast<int>(specs.size());
  const int w = renderer_.geometry().width;
  batch.images.resize(static_cast<size_t>(batch.count) * w * w);
  // Each distinct scan is decoded once per batch (vR uses a scan twice).
  std::map<std::pair<int, int>, std::shared_ptr<const radar::PolarScan>> decoded;
  for (int i = 0; i < batch.count; ++i) {
    const auto key = std::make_pair(specs[i].foray, specs[i].scan);
    auto it = decoded.find(key);
    if (it == decoded.end()) {
      auto scan = caches_[key.first]->Get(key.second);
      if (!scan.ok()) return scan.status();
      it = decoded.emplace(key, *std::move(scan)).first;
    }
    float* image = batch.images.data() + static_cast<size_t>(i) * w * w;
    auto s = renderer_.Render(*it->second, specs[i].roll, image);
    if (!s.ok()) {
      return absl::InvalidArgumentError(
          absl::StrCat(caches_[key.first]->foray().scan_path(key.second), ": ", s.message()));
    }
    radar::ShiftImage(image, w, specs[i].dx, specs[i].dy);
    // Each image of each step gets its own draw, a function of (seed, step, image).
    AugmentConditions(image, w, renderer_.geometry().metres_per_pixel, augment_,
                      StepSeed(seed_ ^ 0xa0c0d1710a5ull, step * 4096 + i));
  }
  return batch;
}

}  // namespace radarplace::train
