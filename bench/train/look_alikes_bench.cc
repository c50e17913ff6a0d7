// What mining look-alike negatives costs (lib/train/look_alikes.h), side by side in one
// run with every n² inner product of the scans, summed: the search skips other cities'
// scans and near ones, then keeps each row's best 8. Sizes are the shipped recipe's:
// 10,562 scans of d = 256 in two cities, poses along a 2 km loop.
// Usage: look_alikes_bench [scans = 10562] [threads = 2]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <vector>

#include "lib/common/parallel_for.h"
#include "lib/train/look_alikes.h"

namespace {

namespace rp = radarplace;

double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

int main(int argc, char** argv) {
  const int n = argc > 1 ? std::atoi(argv[1]) : 10562;
  const int threads = argc > 2 ? std::atoi(argv[2]) : 2;
  constexpr int kDim = 256;
  std::mt19937 rng(7);
  std::normal_distribution<float> normal(0.0f, 1.0f);
  std::vector<float> unit(static_cast<size_t>(n) * kDim);
  for (int i = 0; i < n; ++i) {
    double norm = 0;
    for (int k = 0; k < kDim; ++k) norm += std::pow(unit[size_t(i) * kDim + k] = normal(rng), 2);
    for (int k = 0; k < kDim; ++k) unit[size_t(i) * kDim + k] /= static_cast<float>(std::sqrt(norm));
  }
  std::vector<rp::radar::Pose2D> poses(n);
  std::vector<int> area(n);
  for (int i = 0; i < n; ++i) {
    const double along = std::fmod(i * 2.0, 2000.0);  // drives around a 2 km loop
    poses[i] = {318.0 * std::cos(along / 318.0), 318.0 * std::sin(along / 318.0), 0};
    area[i] = i < n / 2 ? 0 : 1;
  }

  auto start = std::chrono::steady_clock::now();
  std::vector<double> sums(n, 0);
  auto all_pairs = rp::ParallelFor(n, threads, [&](int64_t i) {
    const float* a = unit.data() + i * kDim;
    double total = 0;
    for (int j = 0; j < n; ++j) {
      const float* b = unit.data() + size_t(j) * kDim;
      float s[8] = {0, 0, 0, 0, 0, 0, 0, 0};
      for (int k = 0; k < kDim; k += 8) {
        for (int l = 0; l < 8; ++l) s[l] += a[k + l] * b[k + l];
      }
      total += ((s[0] + s[1]) + (s[2] + s[3])) + ((s[4] + s[5]) + (s[6] + s[7]));
    }
    sums[i] = total;
    return absl::OkStatus();
  });
  const double dots_s = SecondsSince(start);
  start = std::chrono::steady_clock::now();
  auto lists = rp::train::FindLookAlikes(unit, kDim, poses, area, 100, 8, threads);
  const double mining_s = SecondsSince(start);
  if (!all_pairs.ok() || !lists.ok()) {
    std::fprintf(stderr, "look_alikes_bench: %s\n", std::string(lists.status().message()).c_str());
    return 1;
  }
  size_t kept = 0;
  for (const auto& l : *lists) kept += l.size();
  std::printf("look-alike mining, %d scans, d = %d, %d threads\n", n, kDim, threads);
  std::printf("  every inner product, summed        %8.2f s\n", dots_s);
  std::printf("  FindLookAlikes (100 m, best 8)     %8.2f s   %.2fx   (%zu kept)\n", mining_s,
              mining_s / dots_s, kept);
  return sums[0] == 12345.0;  // keeps the summing loop from being optimised away
}
