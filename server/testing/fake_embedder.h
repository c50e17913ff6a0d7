// A model-free Embedder: a fixed random projection of the image, L2-normalised, with
// a small image-dependent variance. Deterministic (the same image always gives the same
// family), so tests can assert exact answers; similar images give similar embeddings,
// so localization against it behaves like a (weak) real model.
//
// Optional artificial latency models a network whose cost is a fixed part per call plus
// a part per image, which is what makes dynamic batching pay off.
//
// Thread-safe: Embed may be called concurrently; counters are atomic.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include "lib/model/embedder.h"

namespace radarplace::server::testing {

struct FakeEmbedderOptions {
  int width = 64;
  double metres_per_pixel = 2.0;
  int dim = 32;
  uint64_t seed = 1;
  std::string model_id;         // empty: "fake-<seed>-d<dim>-w<width>"
  int64_t call_latency_us = 0;   // slept once per Embed call
  int64_t image_latency_us = 0;  // slept per image
  float base_variance = 1e-3f;
  int query_headings = 1;        // ModelInfo::query_headings it reports
  double query_lateral_m = 0;    // ModelInfo::query_lateral_m it reports
};

class FakeEmbedder : public model::Embedder {
 public:
  explicit FakeEmbedder(const FakeEmbedderOptions& options = {});
  const model::ModelInfo& info() const override { return info_; }
  absl::StatusOr<std::vector<model::EmbeddingFamily>> Embed(
      const float* images, int n, const model::EmbedOptions& options) override;

  int64_t calls() const { return calls_.load(); }
  int64_t images() const { return images_.load(); }
  int64_t max_batch_seen() const { return max_batch_.load(); }

 private:
  FakeEmbedderOptions options_;
  model::ModelInfo info_;
  std::vector<float> projection_;  // dim × (width/4)² on a 4×4-pooled image
  std::atomic<int64_t> calls_{0};
  std::atomic<int64_t> images_{0};
  std::atomic<int64_t> max_batch_{0};
};

}  // namespace radarplace::server::testing
