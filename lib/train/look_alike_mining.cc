#include "lib/train/look_alike_mining.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>

#include <torch/torch.h>

#include "lib/common/parallel_for.h"
#include "lib/train/batch_loader.h"

namespace radarplace::train {

absl::StatusOr<std::vector<std::vector<int>>> MineLookAlikes(
    model::EmbeddingNetImpl& net, const std::vector<radar::Foray>& forays,
    const BatchSampler& sampler, const model::NetworkConfig& config,
    const LookAlikeOptions& options, int threads, bool show_progress) {
  const auto start = std::chrono::steady_clock::now();
  const auto& anchors = sampler.anchors();
  const auto& cross = sampler.cross_drive();
  const int w = config.width;
  const int dim = config.dim;
  const size_t n = anchors.size();
  ImageRenderer renderer({w, config.metres_per_pixel});
  std::vector<float> unit(n * dim);
  constexpr int kChunk = 64;
  std::vector<float> images(static_cast<size_t>(kChunk) * w * w);
  const bool was_training = net.is_training();
  net.eval();
  {
    torch::NoGradGuard no_grad;
    for (size_t first = 0; first < n; first += kChunk) {
      const int count = static_cast<int>(std::min<size_t>(kChunk, n - first));
      auto rendered = ParallelFor(count, threads, [&](int64_t k) -> absl::Status {
        const auto [f, i] = anchors[first + k];
        auto scan = forays[f].ReadScan(i);
        if (!scan.ok()) return scan.status();
        return renderer.Render(*scan, 0, images.data() + static_cast<size_t>(k) * w * w);
      });
      if (!rendered.ok()) return rendered;
      auto x = torch::from_blob(images.data(), {count, 1, w, w}, torch::kFloat32);
      auto e = torch::nn::functional::normalize(
                   net.forward(x, /*stochastic=*/false),
                   torch::nn::functional::NormalizeFuncOptions().dim(1))
                   .contiguous();
      std::memcpy(unit.data() + first * dim, e.data_ptr<float>(), sizeof(float) * count * dim);
    }
  }
  net.train(was_training);
  std::vector<radar::Pose2D> poses(n);
  std::vector<int> area(n);
  for (size_t a = 0; a < n; ++a) {
    poses[a] = cross.poses[anchors[a].first][anchors[a].second];
    area[a] = cross.area[anchors[a].first];
  }
  auto lists = FindLookAlikes(unit, dim, poses, area, options.min_separation_m, options.per_scan,
                              threads);
  if (!lists.ok()) return lists.status();
  if (show_progress) {
    size_t found = 0;
    double nearest_m = 0;
    for (size_t a = 0; a < n; ++a) {
      if ((*lists)[a].empty()) continue;
      ++found;
      const auto& b = poses[(*lists)[a].front()];
      nearest_m += std::hypot(b.x - poses[a].x, b.y - poses[a].y);
    }
    std::fprintf(stderr,
                 "look-alikes: %zu of %zu scans have some; the most alike lies %.0f m away on "
                 "average (%.1f s)\n",
                 found, n, found ? nearest_m / found : 0.0,
                 std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  }
  return lists;
}

}  // namespace radarplace::train
