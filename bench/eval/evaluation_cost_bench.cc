// What an evaluation spends beyond its distance matrix, printed side by side in one run:
//   matrix      place::DistanceMatrix, KL between d = 256 families (what `radarplace eval`
//               computes once per method);
//   metrics     Evaluate: Recall@N and precision–recall for every category and boundary;
//   breakdown   ClassifyRecallAtOne for the three categories, once (the Recall@1 miss
//               breakdown; writing an evaluation's outputs runs it five times);
// on query × map matrices of 500 × 500 and 1,000 × 1,000 places along a looping route.
//
//   evaluation_cost_bench [--quick]   (--quick: 500 × 500 only)
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <vector>

#include "lib/eval/metrics.h"
#include "lib/eval/miss_breakdown.h"
#include "lib/place/distances.h"

namespace {

using Clock = std::chrono::steady_clock;
namespace eval = radarplace::eval;
namespace place = radarplace::place;

double Ms(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

constexpr int kDim = 256;

void Run(int n) {
  std::mt19937 rng(n);
  std::normal_distribution<float> g(0, 1);
  std::uniform_real_distribution<float> u(0.5f, 1.5f);
  // Places 2 m apart round a 2 km loop; the query drives it again, some of it backwards.
  std::vector<radarplace::radar::Pose2D> map(n), query(n);
  for (int k = 0; k < n; ++k) {
    const double a = 2.0 * k / 318.0;
    map[k] = {318 * std::cos(a), 318 * std::sin(a), a + M_PI / 2};
    query[k] = {map[k].x + 1, map[k].y, k % 5 == 0 ? a - M_PI / 2 : a + M_PI / 2};
  }
  std::vector<float> mq(size_t(n) * kDim), vq(mq.size()), mm(mq.size()), vm(mq.size());
  for (auto* v : {&mq, &mm}) {
    for (float& x : *v) x = g(rng);
  }
  for (auto* v : {&vq, &vm}) {
    for (float& x : *v) x = 1e-3f * u(rng);
  }
  const place::EmbeddingView qv{mq.data(), vq.data(), n, kDim}, mv{mm.data(), vm.data(), n, kDim};
  std::vector<float> d;
  auto t0 = Clock::now();
  if (!place::DistanceMatrix(place::Metric::kKl, qv, mv, &d).ok()) std::abort();
  const double matrix = Ms(t0);
  const eval::MatrixInput in{d.data(), &query, &map};
  t0 = Clock::now();
  const eval::Evaluation e = eval::Evaluate(in);
  const double metrics = Ms(t0);
  t0 = Clock::now();
  int64_t misses = 0;
  for (eval::Category c : eval::kAllCategories) {
    for (const auto& o : eval::ClassifyRecallAtOne(in, c, {})) misses += eval::IsMiss(o.outcome);
  }
  const double breakdown = Ms(t0);
  std::printf("%5d x %-5d  matrix %8.1f ms   metrics %8.1f ms (%.2fx matrix)   breakdown %6.1f ms "
              "(%.3fx matrix, %.3fx metrics)   [R@1 all %.3f, %lld misses]\n",
              n, n, matrix, metrics, metrics / matrix, breakdown, breakdown / matrix,
              breakdown / metrics, e.RecallN(eval::Category::kAll)->recall[0],
              static_cast<long long>(misses));
}

}  // namespace

int main(int argc, char** argv) {
  const bool quick = argc > 1 && std::strcmp(argv[1], "--quick") == 0;
  Run(500);
  if (!quick) Run(1000);
  return 0;
}
