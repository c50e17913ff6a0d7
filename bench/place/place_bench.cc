// Place-similarity timings, printed side by side in one run:
//  1. query×map distance matrices: blocked BLAS (DistanceMatrix) vs the pair-by-pair
//     reference (NaiveDistanceMatrix), per metric;
//  2. RouteIndex::Search: FAISS candidates alone (Rerank::kCosine) vs FAISS + KL
//     re-ranking of the top K, at 10k and 100k places, d = 4096 (paper) and 256 (lite).
//
//   place_bench [--quick]   (--quick: small sizes only, for a smoke run)
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "lib/place/distances.h"
#include "lib/place/route_index.h"

namespace {

using Clock = std::chrono::steady_clock;
using radarplace::place::Metric;

double Ms(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// Unit-length means and dropout-like variances, as families look after L2 normalisation.
void RandomFamilies(int64_t n, int d, uint32_t seed, std::vector<float>* mean,
                    std::vector<float>* var) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> g(0, 1);
  std::uniform_real_distribution<float> u(0.2f, 2.0f);
  mean->resize(static_cast<size_t>(n) * d);
  var->resize(mean->size());
  const float base_var = 0.1f / d;
  for (int64_t i = 0; i < n; ++i) {
    float* m = mean->data() + i * d;
    double nn = 0;
    for (int k = 0; k < d; ++k) {
      m[k] = g(rng);
      nn += double(m[k]) * m[k];
    }
    const float inv = static_cast<float>(1.0 / std::sqrt(nn));
    for (int k = 0; k < d; ++k) m[k] *= inv;
    float* v = var->data() + i * d;
    for (int k = 0; k < d; ++k) v[k] = base_var * u(rng);
  }
}

void MatrixBench(int n, int m, int d) {
  std::vector<float> qm, qv, pm, pv;
  RandomFamilies(n, d, 1, &qm, &qv);
  RandomFamilies(m, d, 2, &pm, &pv);
  radarplace::place::EmbeddingView q{qm.data(), qv.data(), n, d}, p{pm.data(), pv.data(), m, d};
  for (Metric metric : radarplace::place::kAllMetrics) {
    std::vector<float> a, b;
    auto t0 = Clock::now();
    (void)radarplace::place::NaiveDistanceMatrix(metric, q, p, &a);
    const double naive = Ms(t0);
    t0 = Clock::now();
    (void)radarplace::place::DistanceMatrix(metric, q, p, &b);
    const double blocked = Ms(t0);
    double max_rel = 0;
    for (size_t k = 0; k < a.size(); ++k) {
      max_rel = std::max(max_rel, std::abs(double(a[k]) - b[k]) / (1e-6 + std::abs(double(a[k]))));
    }
    std::printf("%-15s %5d x %5d x %4d  naive %9.1f ms  blocked %8.1f ms  speed-up %6.1fx  max rel diff %.1e\n",
                radarplace::place::MetricName(metric), n, m, d, naive, blocked, naive / blocked,
                max_rel);
  }
}

void SearchBench(int64_t places, int d, int queries, int candidates) {
  std::vector<float> mean, var;
  RandomFamilies(places, d, 3, &mean, &var);
  radarplace::place::RouteIndex index(d);
  auto t0 = Clock::now();
  std::vector<radarplace::place::Place> batch;
  for (int64_t i = 0; i < places; ++i) {
    radarplace::place::Place p;
    p.mean.assign(mean.begin() + i * d, mean.begin() + (i + 1) * d);
    p.variance.assign(var.begin() + i * d, var.begin() + (i + 1) * d);
    p.timestamp_us = i;
    batch.push_back(std::move(p));
    if (batch.size() == 1000 || i + 1 == places) {
      (void)index.AddBatch(std::move(batch));
      batch.clear();
    }
  }
  std::vector<float>().swap(mean);  // the index holds its own copy
  const double build = Ms(t0);
  std::vector<float> qm, qv;
  RandomFamilies(queries, d, 4, &qm, &qv);
  double ms[2] = {0, 0};
  for (int mode = 0; mode < 2; ++mode) {
    radarplace::place::SearchOptions o;
    o.top_k = 1;
    o.num_candidates = candidates;
    o.rerank = mode == 0 ? radarplace::place::Rerank::kCosine : radarplace::place::Rerank::kKl;
    o.faiss_threads = 1;
    (void)index.Search(qm.data(), qv.data(), o);  // warm-up
    t0 = Clock::now();
    for (int q = 0; q < queries; ++q) (void)index.Search(qm.data() + q * d, qv.data() + q * d, o);
    ms[mode] = Ms(t0) / queries;
  }
  std::printf("search %7lld places d=%4d  build %8.0f ms  FAISS top-%d %8.3f ms  +KL re-rank %8.3f ms"
              "  (re-rank +%.1f%%)  1 OpenMP thread/call\n",
              static_cast<long long>(places), d, build, candidates, ms[0], ms[1],
              100 * (ms[1] - ms[0]) / ms[0]);
}

}  // namespace

int main(int argc, char** argv) {
  const bool quick = argc > 1 && std::strcmp(argv[1], "--quick") == 0;
  std::printf("== distance matrices (query x map x d)\n");
  MatrixBench(200, 300, 256);
  if (!quick) {
    MatrixBench(500, 500, 256);
    MatrixBench(300, 300, 4096);
  }
  std::printf("== route search (single query per call, K = 25 candidates)\n");
  SearchBench(10000, 256, quick ? 20 : 200, 25);
  if (!quick) {
    SearchBench(10000, 4096, 100, 25);
    SearchBench(100000, 256, 100, 25);
    SearchBench(100000, 4096, 20, 25);
  }
  return 0;
}
