#include "server/testing/fake_embedder.h"

#include <chrono>
#include <cmath>
#include <random>
#include <thread>

#include "absl/strings/str_cat.h"

namespace radarplace::server::testing {

namespace {
constexpr int kPool = 4;  // pooling makes the projection tolerant of small shifts
}

FakeEmbedder::FakeEmbedder(const FakeEmbedderOptions& options) : options_(options) {
  info_.model_id = options.model_id.empty()
                       ? absl::StrCat("fake-", options.seed, "-d", options.dim, "-w", options.width)
                       : options.model_id;
  info_.backbone = "fake";
  info_.width = options.width;
  info_.metres_per_pixel = options.metres_per_pixel;
  info_.dim = options.dim;
  info_.default_samples = 24;
  info_.dropout = 0.5;
  info_.strategy = "none";
  info_.query_headings = options.query_headings;
  info_.query_lateral_m = options.query_lateral_m;
  const int cells = (options.width / kPool) * (options.width / kPool);
  projection_.resize(static_cast<size_t>(options.dim) * cells);
  std::mt19937_64 rng(options.seed);
  std::normal_distribution<float> normal(0.0f, 1.0f);
  for (float& w : projection_) w = normal(rng);
}

absl::StatusOr<std::vector<model::EmbeddingFamily>> FakeEmbedder::Embed(
    const float* images, int n, const model::EmbedOptions& options) {
  if (n < 0) return absl::InvalidArgumentError("n: negative");
  calls_.fetch_add(1);
  images_.fetch_add(n);
  int64_t seen = max_batch_.load();
  while (n > seen && !max_batch_.compare_exchange_weak(seen, n)) {
  }
  const int64_t sleep_us = options_.call_latency_us + options_.image_latency_us * n;
  if (sleep_us > 0) std::this_thread::sleep_for(std::chrono::microseconds(sleep_us));

  const int w = options_.width;
  const int pooled = w / kPool;
  const int cells = pooled * pooled;
  const int d = options_.dim;
  std::vector<float> pool(cells);
  std::vector<model::EmbeddingFamily> out(n);
  for (int k = 0; k < n; ++k) {
    const float* image = images + static_cast<size_t>(k) * w * w;
    std::fill(pool.begin(), pool.end(), 0.0f);
    for (int r = 0; r < pooled * kPool; ++r) {
      for (int c = 0; c < pooled * kPool; ++c) {
        pool[(r / kPool) * pooled + c / kPool] += image[r * w + c];
      }
    }
    std::vector<float> e(d, 0.0f);
    double norm = 0;
    for (int j = 0; j < d; ++j) {
      const float* row = projection_.data() + static_cast<size_t>(j) * cells;
      double sum = 0;
      for (int i = 0; i < cells; ++i) sum += row[i] * pool[i];
      e[j] = static_cast<float>(sum);
      norm += sum * sum;
    }
    norm = std::sqrt(norm);
    if (norm == 0) {
      e[0] = 1.0f;  // a blank image still has a defined (unit) embedding
    } else {
      for (float& v : e) v = static_cast<float>(v / norm);
    }
    model::EmbeddingFamily& family = out[k];
    family.deterministic = e;
    if (!options.deterministic_only) {
      family.samples = options.samples > 0 ? options.samples : info_.default_samples;
      family.mean = e;
      family.variance.resize(d);
      for (int j = 0; j < d; ++j) {
        family.variance[j] = options_.base_variance * (1.0f + std::fabs(e[j]));
      }
    }
  }
  return out;
}

}  // namespace radarplace::server::testing
