#include "lib/sequence/seqslam.h"

#include <algorithm>
#include <cmath>
#include <thread>

#include "absl/strings/str_cat.h"

namespace radarplace::sequence {

absl::Status SeqSlamMatrix(const std::vector<float>& distances, int64_t nq, int64_t nm,
                           const SeqSlamOptions& o, std::vector<float>* out) {
  if (nq < 1 || nm < 1 || static_cast<int64_t>(distances.size()) != nq * nm) {
    return absl::InvalidArgumentError(absl::StrCat("seqslam: expected ", nq, " × ", nm,
                                                   " distances, got ", distances.size()));
  }
  if (o.window < 1) return absl::InvalidArgumentError(absl::StrCat("seqslam.window: expected >= 1, got ", o.window));
  if (o.contrast_window < 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("seqslam.contrast_window: expected >= 1, got ", o.contrast_window));
  }
  if (!(o.min_velocity >= 0 && o.max_velocity >= o.min_velocity && o.velocity_step > 0)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "seqslam velocities: expected 0 <= min_velocity <= max_velocity and velocity_step > 0, got ",
        o.min_velocity, ", ", o.max_velocity, ", ", o.velocity_step));
  }
  // 1. Contrast enhancement, row by row with running sums over the column window.
  std::vector<float> enhanced(distances.size());
  for (int64_t i = 0; i < nq; ++i) {
    const float* row = distances.data() + i * nm;
    float worst = -INFINITY;
    for (int64_t j = 0; j < nm; ++j) {
      if (std::isfinite(row[j])) worst = std::max(worst, row[j]);
    }
    std::vector<double> v(nm), prefix(nm + 1, 0.0), prefix2(nm + 1, 0.0);
    for (int64_t j = 0; j < nm; ++j) {
      v[j] = std::isfinite(row[j]) ? row[j] : (std::isfinite(worst) ? worst : 0.0);
      prefix[j + 1] = prefix[j] + v[j];
      prefix2[j + 1] = prefix2[j] + v[j] * v[j];
    }
    for (int64_t j = 0; j < nm; ++j) {
      const int64_t lo = std::max<int64_t>(0, j - o.contrast_window);
      const int64_t hi = std::min<int64_t>(nm, j + o.contrast_window + 1);
      const double n = static_cast<double>(hi - lo);
      const double mean = (prefix[hi] - prefix[lo]) / n;
      const double var = std::max(0.0, (prefix2[hi] - prefix2[lo]) / n - mean * mean);
      const double sd = std::sqrt(var);
      enhanced[i * nm + j] = static_cast<float>(sd > 1e-12 ? (v[j] - mean) / sd : 0.0);
    }
  }
  // 2. Straight-line search ending at each (i, j); lines are straight, so one inside the
  //    map at both ends is inside throughout.
  std::vector<double> velocities;
  for (double v = o.min_velocity; v <= o.max_velocity + 1e-9; v += o.velocity_step) {
    velocities.push_back(v);
    if (o.both_directions && v > 0) velocities.push_back(-v);
  }
  out->assign(distances.size(), 0.0f);
  auto rows = [&](int64_t begin, int64_t end) {
    for (int64_t i = begin; i < end; ++i) {
      const int64_t len = std::min<int64_t>(o.window, i + 1);
      for (int64_t j = 0; j < nm; ++j) {
        double best = INFINITY;
        for (double v : velocities) {
          // Lines that leave the map are not trajectories: a shorter average would be
          // noisier and win the minimum by chance at the map's ends.
          const int64_t end_col = j - static_cast<int64_t>(std::lround(v * static_cast<double>(len - 1)));
          if (end_col < 0 || end_col >= nm) continue;
          double sum = 0;
          for (int64_t k = 0; k < len; ++k) {
            const int64_t col = j - static_cast<int64_t>(std::lround(v * static_cast<double>(k)));
            sum += enhanced[(i - k) * nm + col];
          }
          best = std::min(best, sum / static_cast<double>(len));
        }
        (*out)[i * nm + j] = static_cast<float>(best);  // +inf: no trajectory fits
      }
    }
  };
  const int threads = std::max(1, o.threads);
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t) {
    pool.emplace_back(rows, nq * t / threads, nq * (t + 1) / threads);
  }
  for (auto& t : pool) t.join();
  return absl::OkStatus();
}

}  // namespace radarplace::sequence
