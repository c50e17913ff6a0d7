#include "server/embed_batcher.h"

#include <algorithm>
#include <chrono>
#include <cstring>

#include "absl/strings/str_cat.h"
#include "server/metrics.h"
#include "spdlog/spdlog.h"

namespace radarplace::server {

struct EmbedBatcher::Job {
  std::vector<float> images;
  int n = 0;
  model::EmbedOptions options;
  absl::Time deadline;
  std::chrono::steady_clock::time_point enqueued;
  // Completion, guarded by done_mutex.
  std::mutex done_mutex;
  std::condition_variable done_cv;
  bool done = false;
  bool abandoned = false;  // the caller gave up (deadline): skip if not started
  absl::StatusOr<std::vector<model::EmbeddingFamily>> result = absl::UnknownError("pending");

  void Finish(absl::StatusOr<std::vector<model::EmbeddingFamily>> value) {
    std::lock_guard<std::mutex> lock(done_mutex);
    result = std::move(value);
    done = true;
    done_cv.notify_all();
  }
};

namespace {

// Jobs share one network call only when they ask for the same kind of family.
bool SameKind(const model::EmbedOptions& a, const model::EmbedOptions& b) {
  return a.samples == b.samples && a.deterministic_only == b.deterministic_only &&
         a.seed == b.seed;
}

}  // namespace

EmbedBatcher::EmbedBatcher(std::shared_ptr<model::Embedder> embedder,
                           const BatchingOptions& options, ServerMetrics* metrics)
    : embedder_(std::move(embedder)), options_(options), metrics_(metrics) {
  options_.max_batch = std::max(1, options_.max_batch);
  options_.workers = std::max(1, options_.workers);
  options_.max_queue = std::max(1, options_.max_queue);
  for (int i = 0; i < options_.workers; ++i) workers_.emplace_back([this] { WorkerLoop(); });
}

EmbedBatcher::~EmbedBatcher() {
  std::deque<std::shared_ptr<Job>> orphans;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
    orphans.swap(queue_);
    queued_images_ = 0;
  }
  work_ready_.notify_all();
  for (auto& job : orphans) job->Finish(absl::UnavailableError("embedding service shutting down"));
  for (auto& worker : workers_) worker.join();
}

int EmbedBatcher::queued_images() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return queued_images_;
}

absl::StatusOr<std::vector<model::EmbeddingFamily>> EmbedBatcher::Embed(
    std::vector<float> images, int n, const model::EmbedOptions& options, absl::Time deadline) {
  const size_t pixels = static_cast<size_t>(info().width) * info().width;
  if (n <= 0 || images.size() != pixels * static_cast<size_t>(n)) {
    return absl::InvalidArgumentError(absl::StrCat("images: expected ", n, " x ", pixels,
                                                   " floats, got ", images.size()));
  }
  if (deadline <= absl::Now()) return absl::DeadlineExceededError("deadline passed before embedding");
  auto job = std::make_shared<Job>();
  job->images = std::move(images);
  job->n = n;
  job->options = options;
  job->deadline = deadline;
  job->enqueued = std::chrono::steady_clock::now();
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (stopping_) return absl::UnavailableError("embedding service shutting down");
    if (queued_images_ + n > options_.max_queue && queued_images_ > 0) {
      return absl::ResourceExhaustedError(absl::StrCat(
          "embedding queue full: ", queued_images_, " images queued, limit ", options_.max_queue));
    }
    queue_.push_back(job);
    queued_images_ += n;
    ++arrivals_;
    if (metrics_) metrics_->SetQueueDepth(queued_images_);
  }
  work_ready_.notify_all();

  std::unique_lock<std::mutex> lock(job->done_mutex);
  bool finished = true;
  if (deadline == absl::InfiniteFuture()) {
    job->done_cv.wait(lock, [&] { return job->done; });
  } else {
    finished = job->done_cv.wait_until(lock, absl::ToChronoTime(deadline), [&] { return job->done; });
  }
  if (!finished) {
    job->abandoned = true;  // read by the worker under done_mutex
    return absl::DeadlineExceededError("deadline exceeded while waiting for the embedding network");
  }
  return std::move(job->result);
}

std::vector<std::shared_ptr<EmbedBatcher::Job>> EmbedBatcher::TakeBatch(
    std::unique_lock<std::mutex>& lock) {
  work_ready_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
  if (stopping_) return {};
  const auto close_at = queue_.front()->enqueued +
                        std::chrono::microseconds(std::max<int64_t>(0, options_.max_queue_delay_us));
  const model::EmbedOptions kind = queue_.front()->options;
  std::vector<std::shared_ptr<Job>> batch;
  int images = 0;
  while (true) {
    // Move every compatible job that still fits, in arrival order.
    for (auto it = queue_.begin(); it != queue_.end();) {
      Job& job = **it;
      bool fits = batch.empty() || images + job.n <= options_.max_batch;
      if (SameKind(job.options, kind) && fits) {
        images += job.n;
        queued_images_ -= job.n;
        batch.push_back(*it);
        it = queue_.erase(it);
        if (images >= options_.max_batch) break;
      } else {
        ++it;
      }
    }
    if (images >= options_.max_batch || options_.max_batch == 1) break;
    // Wait for a new arrival (not merely a non-empty queue: what is left may not fit).
    const uint64_t seen = arrivals_;
    if (!work_ready_.wait_until(lock, close_at, [&] { return stopping_ || arrivals_ != seen; })) {
      break;
    }
    if (stopping_) break;
  }
  if (metrics_) metrics_->SetQueueDepth(queued_images_);
  return batch;
}

void EmbedBatcher::WorkerLoop() {
  while (true) {
    std::vector<std::shared_ptr<Job>> batch;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      batch = TakeBatch(lock);
      if (batch.empty() && stopping_) return;
    }
    if (!batch.empty()) RunBatch(batch);
  }
}

void EmbedBatcher::RunBatch(const std::vector<std::shared_ptr<Job>>& batch) {
  // Drop jobs whose callers have gone; do not spend the network on them.
  std::vector<std::shared_ptr<Job>> live;
  const absl::Time now = absl::Now();
  for (const auto& job : batch) {
    std::lock_guard<std::mutex> lock(job->done_mutex);
    if (!job->abandoned && job->deadline > now) live.push_back(job);
  }
  for (const auto& job : batch) {
    if (std::find(live.begin(), live.end(), job) == live.end()) {
      job->Finish(absl::DeadlineExceededError("deadline passed while queued"));
    }
  }
  if (live.empty()) return;
  const size_t pixels = static_cast<size_t>(info().width) * info().width;
  int total = 0;
  for (const auto& job : live) total += job->n;
  std::vector<float> images;
  const float* input = nullptr;
  if (live.size() == 1) {
    input = live.front()->images.data();
  } else {
    images.resize(pixels * total);
    size_t at = 0;
    for (const auto& job : live) {
      std::memcpy(images.data() + at, job->images.data(), job->images.size() * sizeof(float));
      at += job->images.size();
    }
    input = images.data();
  }
  if (metrics_) metrics_->RecordBatch(total);
  spdlog::debug("embed batch: {} requests, {} images", live.size(), total);
  auto families = embedder_->Embed(input, total, live.front()->options);
  if (!families.ok()) {
    for (const auto& job : live) job->Finish(families.status());
    return;
  }
  if (static_cast<int>(families->size()) != total) {
    for (const auto& job : live) {
      job->Finish(absl::InternalError(absl::StrCat("embedder returned ", families->size(),
                                                   " families for ", total, " images")));
    }
    return;
  }
  size_t at = 0;
  for (const auto& job : live) {
    std::vector<model::EmbeddingFamily> mine(std::make_move_iterator(families->begin() + at),
                                             std::make_move_iterator(families->begin() + at + job->n));
    at += job->n;
    job->Finish(std::move(mine));
  }
}

}  // namespace radarplace::server
