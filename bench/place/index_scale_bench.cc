// Fleet-scale route search, side by side in one run:
//  1. per-query search time (p50 / p99, one thread, 50 candidates re-ranked by KL) and
//     Recall@1 of noisy revisits for flat (exact), HNSW and IVF structures, at 10k and
//     100k places (d = 256) and 1M places (d = 64, a compact route's length);
//  2. memory per place, exact vs compact families, at d = 256 and d = 4096.
// Families are synthetic: unit means drawn from a low-dimensional latent space (real
// embeddings of a city occupy few directions; uniform random vectors would make every
// approximate index look worse than it is on real routes) with dropout-like variances.
//
//   index_scale_bench [--quick] [--no-million | --million-only]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "lib/place/family_projection.h"
#include "lib/place/route_index.h"

namespace {

using Clock = std::chrono::steady_clock;
using radarplace::place::FamilyProjection;
using radarplace::place::Place;
using radarplace::place::RouteIndex;
using radarplace::place::RouteIndexOptions;
using radarplace::place::SearchKind;

double Seconds(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

struct Families {
  int d = 0;
  std::vector<float> mean, var;
};

// n families: mean = normalise(A z + 0.15 ε), z ~ N(0, I_latent), ε ~ N(0, I_d / d).
Families Synthetic(int64_t n, int d, int latent, uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> g(0, 1);
  std::uniform_real_distribution<float> u(0.5f, 1.5f);
  std::vector<float> a(static_cast<size_t>(d) * latent);
  for (float& v : a) v = g(rng) / std::sqrt(float(latent));
  Families f;
  f.d = d;
  f.mean.resize(static_cast<size_t>(n) * d);
  f.var.resize(f.mean.size());
  std::vector<float> z(latent);
  const float noise = 0.15f / std::sqrt(float(d));
  for (int64_t i = 0; i < n; ++i) {
    for (float& v : z) v = g(rng);
    float* m = f.mean.data() + i * d;
    double nn = 0;
    for (int k = 0; k < d; ++k) {
      float s = 0;
      for (int l = 0; l < latent; ++l) s += a[size_t(k) * latent + l] * z[l];
      m[k] = s + noise * g(rng);
      nn += double(m[k]) * m[k];
    }
    const float inv = static_cast<float>(1 / std::sqrt(nn));
    for (int k = 0; k < d; ++k) m[k] *= inv;
    float* v = f.var.data() + i * d;
    for (int k = 0; k < d; ++k) v[k] = (0.05f / d) * u(rng);
  }
  return f;
}

std::vector<Place> ToPlaces(const Families& f, int64_t first, int64_t n) {
  std::vector<Place> places(n);
  for (int64_t i = 0; i < n; ++i) {
    const float* m = f.mean.data() + (first + i) * f.d;
    const float* v = f.var.data() + (first + i) * f.d;
    places[i].mean.assign(m, m + f.d);
    places[i].variance.assign(v, v + f.d);
    places[i].timestamp_us = first + i;
    places[i].run = "synthetic";
  }
  return places;
}

void AddAll(const Families& f, RouteIndex* index) {
  const int64_t n = static_cast<int64_t>(f.mean.size() / f.d);
  for (int64_t first = 0; first < n; first += 50000) {
    (void)index->AddBatch(ToPlaces(f, first, std::min<int64_t>(50000, n - first)));
  }
}

// A revisit of place i: its mean moved by `noise` of its length, renormalised.
void Revisit(const Families& f, int64_t i, float noise, std::mt19937* rng, std::vector<float>* q) {
  std::normal_distribution<float> g(0, noise / std::sqrt(float(f.d)));
  q->assign(f.mean.begin() + i * f.d, f.mean.begin() + (i + 1) * f.d);
  double nn = 0;
  for (float& v : *q) nn += std::pow(v += g(*rng), 2);
  for (float& v : *q) v /= static_cast<float>(std::sqrt(nn));
}

struct Row {
  double build_s = 0, p50_us = 0, p99_us = 0, recall = 0, agree = 0, bytes_per_place = 0;
};

void PrintRow(const char* what, int64_t n, int d, const Row& r, const Row* exact) {
  std::printf("%-6s n=%-8lld d=%-5d build %7.1f s  p50 %9.1f us  p99 %9.1f us  R@1 %.3f  "
              "top-1 = exact %.3f  %6.0f B/place",
              what, static_cast<long long>(n), d, r.build_s, r.p50_us, r.p99_us, r.recall,
              r.agree, r.bytes_per_place);
  if (exact != nullptr && r.p50_us > 0) std::printf("  speed-up %.1fx", exact->p50_us / r.p50_us);
  std::printf("\n");
  std::fflush(stdout);
}

// Times `queries` revisits; recall = top-1 is the revisited place; agreement with
// `exact_top` (the flat index's answers) when given.
Row Measure(const RouteIndex& index, const Families& f, int queries, std::vector<int64_t>* top,
            const std::vector<int64_t>* exact_top) {
  const int64_t n = static_cast<int64_t>(index.size());
  std::mt19937 rng(1234);
  std::uniform_int_distribution<int64_t> pick(0, n - 1);
  std::vector<float> q;
  std::vector<double> us;
  int hits = 0, agree = 0;
  top->clear();
  radarplace::place::SearchOptions o;
  o.top_k = 1;
  o.num_candidates = 50;
  for (int i = 0; i < queries + 10; ++i) {
    const int64_t target = pick(rng);
    Revisit(f, target, 0.3f, &rng, &q);
    const float* var = f.var.data() + target * f.d;
    const auto t0 = Clock::now();
    auto r = index.Search(q.data(), var, o);
    const double t = Seconds(t0) * 1e6;
    if (i < 10) continue;  // warm-up
    us.push_back(t);
    const int64_t got = r.ok() && !r->empty() ? (*r)[0].place_id : -1;
    hits += got == target;
    top->push_back(got);
    if (exact_top) agree += got == (*exact_top)[top->size() - 1];
  }
  std::sort(us.begin(), us.end());
  Row row;
  row.p50_us = us[us.size() / 2];
  row.p99_us = us[std::min(us.size() - 1, us.size() * 99 / 100)];
  row.recall = double(hits) / queries;
  row.agree = exact_top ? double(agree) / queries : 1.0;
  row.bytes_per_place = double(index.MemoryBytes()) / n;
  return row;
}

void ScaleRow(int64_t n, int d, int queries, bool with_flat) {
  const Families f = Synthetic(n, d, 24, 7);
  std::vector<int64_t> exact_top, top;
  Row exact;
  bool have_exact = false;
  if (with_flat) {
    RouteIndex flat(d);
    auto t0 = Clock::now();
    AddAll(f, &flat);
    const double build = Seconds(t0);
    exact = Measure(flat, f, queries, &exact_top, nullptr);
    exact.build_s = build;
    have_exact = true;
    PrintRow("flat", n, d, exact, nullptr);
  }
  for (SearchKind kind : {SearchKind::kHnsw, SearchKind::kIvf}) {
    RouteIndexOptions o;
    o.search.kind = kind;
    RouteIndex index(d, o);
    auto t0 = Clock::now();
    AddAll(f, &index);
    if (kind == SearchKind::kIvf) {
      // Cells trained on the first batch only would be too few; train on all.
      index.Rebuild(o.search);
    }
    const double build = Seconds(t0);
    Row r = Measure(index, f, queries, &top, have_exact ? &exact_top : nullptr);
    r.build_s = build;
    PrintRow(kind == SearchKind::kHnsw ? "hnsw" : "ivf", n, d, r, have_exact ? &exact : nullptr);
  }
}

void MemoryRow(int d, int k, int64_t n) {
  const Families f = Synthetic(n, d, 24, 11);
  RouteIndex exact(d);
  AddAll(f, &exact);
  auto projection = FamilyProjection::Fit("bench", d, f.mean.data(), n, {k, false});
  if (!projection.ok()) {
    std::printf("projection: %s\n", std::string(projection.status().message()).c_str());
    return;
  }
  RouteIndexOptions o;
  o.model_id = "bench";
  o.projection = std::make_shared<const FamilyProjection>(std::move(*projection));
  auto compact = RouteIndex::Create(d, o);
  AddAll(f, &*compact);
  const double e = double(exact.MemoryBytes()) / n, c = double(compact->MemoryBytes()) / n;
  const double ed = double(exact.Serialize().size()) / n, cd = double(compact->Serialize().size()) / n;
  std::printf("memory d=%-5d exact %8.0f B/place (disk %8.0f)  compact k=%-4d %6.0f B/place "
              "(disk %6.0f)  %.1fx smaller in memory\n",
              d, e, ed, k, c, cd, e / c);
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  bool quick = false, million = true, only_million = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--quick") {
      quick = true;
    } else if (a == "--no-million") {
      million = false;
    } else if (a == "--million-only") {
      only_million = true;
    } else {
      std::fprintf(stderr, "usage: index_scale_bench [--quick] [--no-million | --million-only]\n");
      return 2;
    }
  }
  if (only_million) {
    std::printf("== search per query (1 thread, 50 candidates, KL re-rank) ==\n");
    ScaleRow(1000000, 64, 500, true);
    return 0;
  }
  std::printf("== memory per place: exact vs compact (PCA + 8-bit variances) ==\n");
  MemoryRow(256, 64, quick ? 2000 : 10000);
  MemoryRow(4096, 256, quick ? 1000 : 4000);
  std::printf("\n== search per query (1 thread, 50 candidates, KL re-rank) ==\n");
  const int queries = quick ? 100 : 500;
  ScaleRow(10000, 256, queries, true);
  if (quick) return 0;
  ScaleRow(100000, 256, queries, true);
  if (million) ScaleRow(1000000, 64, queries, true);
  return 0;
}
