// Dynamic batching in front of an Embedder: concurrent requests are gathered into one
// network call of up to max_batch images, waiting at most max_queue_delay for company
// (as Triton's dynamic batcher does). The network runs on the batcher's own worker
// threads; callers only wait. A full queue is refused at once (RESOURCE_EXHAUSTED)
// instead of growing without bound; a caller whose deadline passes gets
// DEADLINE_EXCEEDED and its images are dropped if they have not started.
//
// Thread-safe: Embed may be called from any number of threads.
#pragma once

#include <condition_variable>
#include <deque>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/time/time.h"
#include "lib/model/embedder.h"
#include "server/server.h"

namespace radarplace::server {

class ServerMetrics;

class EmbedBatcher {
 public:
  // `metrics` may be null. Starts options.workers threads.
  EmbedBatcher(std::shared_ptr<model::Embedder> embedder, const BatchingOptions& options,
               ServerMetrics* metrics);
  // Fails everything still queued with UNAVAILABLE and joins the workers.
  ~EmbedBatcher();

  const model::ModelInfo& info() const { return embedder_->info(); }

  // Embeds n images (n × W × W floats in [0, 1]). Blocks until done or `deadline`.
  absl::StatusOr<std::vector<model::EmbeddingFamily>> Embed(std::vector<float> images, int n,
                                                            const model::EmbedOptions& options,
                                                            absl::Time deadline);

  // Images currently queued (not yet taken by a worker).
  int queued_images() const;

 private:
  struct Job;
  void WorkerLoop();
  // Takes the next batch from the queue (lock held); empty when stopping.
  std::vector<std::shared_ptr<Job>> TakeBatch(std::unique_lock<std::mutex>& lock);
  void RunBatch(const std::vector<std::shared_ptr<Job>>& batch);

  std::shared_ptr<model::Embedder> embedder_;
  BatchingOptions options_;
  ServerMetrics* metrics_;

  mutable std::mutex mutex_;
  std::condition_variable work_ready_;
  std::deque<std::shared_ptr<Job>> queue_;
  int queued_images_ = 0;
  uint64_t arrivals_ = 0;  // jobs ever queued; wakes a batch that waits for company
  bool stopping_ = false;
  std::vector<std::thread> workers_;
};

}  // namespace radarplace::server
