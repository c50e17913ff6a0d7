#include "lib/train/look_alikes.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "absl/strings/str_cat.h"
#include "lib/common/parallel_for.h"

namespace radarplace::train {
namespace {

// Eight partial sums let the compiler keep several multiply-adds in flight; a plain
// float reduction is serial without -ffast-math.
float Dot(const float* a, const float* b, int dim) {
  float s[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  int i = 0;
  for (; i + 8 <= dim; i += 8) {
    for (int k = 0; k < 8; ++k) s[k] += a[i + k] * b[i + k];
  }
  float total = ((s[0] + s[1]) + (s[2] + s[3])) + ((s[4] + s[5]) + (s[6] + s[7]));
  for (; i < dim; ++i) total += a[i] * b[i];
  return total;
}

}  // namespace

absl::Status CheckLookAlikeShare(double share) {
  if (!(share >= 0 && share < 1)) {
    return absl::InvalidArgumentError(
        absl::StrCat("look-alike share: expected 0 (off) to below 1, got ", share));
  }
  return absl::OkStatus();
}

absl::Status ValidateLookAlikeOptions(const LookAlikeOptions& o) {
  if (auto s = CheckLookAlikeShare(o.share); !s.ok()) return s;
  if (!(o.min_separation_m > 0)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "look-alike separation: expected > 0 metres, got ", o.min_separation_m));
  }
  if (o.per_scan < 1 || o.per_scan > 256) {
    return absl::InvalidArgumentError(
        absl::StrCat("look-alikes per scan: expected 1 to 256, got ", o.per_scan));
  }
  return absl::OkStatus();
}

absl::StatusOr<std::vector<std::vector<int>>> FindLookAlikes(
    const std::vector<float>& unit_embeddings, int dim, const std::vector<radar::Pose2D>& poses,
    const std::vector<int>& area, double min_separation_m, int per_scan, int threads) {
  const size_t n = poses.size();
  if (dim < 1 || unit_embeddings.size() != n * static_cast<size_t>(dim) || area.size() != n) {
    return absl::InvalidArgumentError(absl::StrCat(
        "look-alikes: expected ", n, " areas and ", n, " × ", dim, " embedding values, got ",
        area.size(), " and ", unit_embeddings.size()));
  }
  if (per_scan < 1) {
    return absl::InvalidArgumentError(absl::StrCat("look-alikes per scan: expected >= 1, got ", per_scan));
  }
  const double min_sq = min_separation_m * min_separation_m;
  std::vector<std::vector<int>> out(n);
  auto status = ParallelFor(static_cast<int64_t>(n), threads, [&](int64_t row) {
    const size_t i = static_cast<size_t>(row);
    const float* a = unit_embeddings.data() + i * dim;
    // (similarity, index), best first; kept short, so insertion beats a heap.
    std::vector<std::pair<float, int>> best;
    best.reserve(per_scan + 1);
    for (size_t j = 0; j < n; ++j) {
      if (j == i || area[j] != area[i]) continue;
      const double dx = poses[j].x - poses[i].x, dy = poses[j].y - poses[i].y;
      if (dx * dx + dy * dy < min_sq) continue;
      const float s = Dot(a, unit_embeddings.data() + j * dim, dim);
      if (static_cast<int>(best.size()) == per_scan && !(s > best.back().first)) continue;
      auto at = std::find_if(best.begin(), best.end(), [s](const auto& b) { return s > b.first; });
      best.insert(at, {s, static_cast<int>(j)});
      if (static_cast<int>(best.size()) > per_scan) best.pop_back();
    }
    out[i].reserve(best.size());
    for (const auto& b : best) out[i].push_back(b.second);
    return absl::OkStatus();
  });
  if (!status.ok()) return status;
  return out;
}

}  // namespace radarplace::train
