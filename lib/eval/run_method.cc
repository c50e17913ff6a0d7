#include "lib/eval/run_method.h"

#include <algorithm>
#include <chrono>
#include <cstdio>

#include "absl/strings/str_cat.h"

namespace radarplace::eval {
namespace {

MethodResult Skeleton(const radar::Foray& map, const radar::Foray& query, const std::string& name,
                      const std::string& method) {
  MethodResult r;
  r.name = name;
  r.method = method;
  r.map_dir = map.dir();
  r.query_dir = query.dir();
  r.map_timestamps = map.timestamps_us();
  r.query_timestamps = query.timestamps_us();
  r.map_poses = map.poses();
  r.query_poses = query.poses();
  return r;
}

double SecondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

absl::Status RequireGroundTruth(const radar::Foray& foray) {
  if (!foray.has_ground_truth() || foray.poses().size() != foray.size()) {
    return absl::FailedPreconditionError(absl::StrCat(
        foray.dir(), ": evaluation needs ground truth (gps/ins.csv or global_pose.csv)"));
  }
  return absl::OkStatus();
}

absl::StatusOr<MethodResult> EvaluateEmbeddings(const radar::Foray& map,
                                                const radar::Foray& query,
                                                const ForayEmbeddings& map_embeddings,
                                                const ForayEmbeddings& query_embeddings,
                                                place::Metric metric, const std::string& name,
                                                const EvalOptions& options,
                                                float variance_floor,
                                                double variance_prior_samples,
                                                bool normalize_variance_scale) {
  if (auto s = RequireGroundTruth(map); !s.ok()) return s;
  if (auto s = RequireGroundTruth(query); !s.ok()) return s;
  if (map_embeddings.rows != static_cast<int64_t>(map.size()) ||
      query_embeddings.rows != static_cast<int64_t>(query.size())) {
    return absl::InvalidArgumentError(absl::StrCat(
        "evaluation: embeddings (", query_embeddings.rows, " query, ", map_embeddings.rows,
        " map) do not match the forays (", query.size(), ", ", map.size(), " scans)"));
  }
  if (map_embeddings.views != 1) {
    return absl::InvalidArgumentError(absl::StrCat(
        "evaluation: the map is embedded as driven (1 view), got ", map_embeddings.views));
  }
  const auto t0 = std::chrono::steady_clock::now();
  MethodResult r = Skeleton(map, query, name, place::MetricName(metric));
  place::DistanceMatrixOptions dm;
  dm.variance_floor = variance_floor;
  place::EmbeddingView query_view = query_embeddings.View(metric);
  place::EmbeddingView map_view = map_embeddings.View(metric);
  // Copies of the variances, only where they are shrunk or rescaled.
  std::vector<float> query_adjusted, map_adjusted;
  if (place::MetricUsesVariance(metric)) {
    if (variance_prior_samples != 0 || normalize_variance_scale) {
      query_adjusted = query_embeddings.variance;
      map_adjusted = map_embeddings.variance;
      query_view.variance = query_adjusted.data();
      map_view.variance = map_adjusted.data();
    }
    if (variance_prior_samples != 0) {
      for (auto [v, e] : {std::pair{&query_adjusted, &query_embeddings},
                          std::pair{&map_adjusted, &map_embeddings}}) {
        if (auto s = place::ShrinkFamilyVariances(v->data(), e->rows, e->dim, e->samples,
                                                  variance_prior_samples);
            !s.ok()) {
          return s;
        }
      }
      r.notes.push_back(absl::StrCat("variances shrunk toward each family's mean by ",
                                     variance_prior_samples, " pseudo-samples (T = ",
                                     map_embeddings.samples, ")"));
    }
    if (normalize_variance_scale) {
      const double target = place::GeometricMeanVariance(map_adjusted.data(), map_embeddings.rows,
                                                         map_embeddings.dim, variance_floor);
      for (auto [v, e] : {std::pair{&query_adjusted, &query_embeddings},
                          std::pair{&map_adjusted, &map_embeddings}}) {
        if (auto s = place::NormalizeFamilyVarianceScale(v->data(), e->rows, e->dim,
                                                         variance_floor, target);
            !s.ok()) {
          return s;
        }
      }
      r.notes.push_back(absl::StrCat("every family's variances scaled to the map's geometric-mean "
                                     "variance ", target));
    }
    if (place::MetricIsKl(metric)) {
      r.notes.push_back(absl::StrCat("variance floor ", variance_floor));
    }
    r.notes.push_back("map " + DescribeVariances(map_embeddings, variance_floor));
    r.notes.push_back("query " + DescribeVariances(query_embeddings, variance_floor));
  }
  if (auto s = place::DistanceMatrix(metric, query_view, map_view, &r.distances, dm);
      !s.ok()) {
    return s;
  }
  if (const int h = query_embeddings.views; h > 1) {
    // Heading and lateral search: a query's distance to a place is its nearest view's.
    const int64_t nq = query_embeddings.rows, nm = map_embeddings.rows;
    std::vector<float> nearest(static_cast<size_t>(nq) * nm);
    for (int64_t q = 0; q < nq; ++q) {
      for (int64_t m = 0; m < nm; ++m) {
        float best = r.distances[(q * h) * nm + m];
        for (int k = 1; k < h; ++k) best = std::min(best, r.distances[(q * h + k) * nm + m]);
        nearest[q * nm + m] = best;
      }
    }
    r.distances = std::move(nearest);
    r.notes.push_back(absl::StrCat("query search: each query at ", h,
                                   " views, its distance to a place the nearest of them"));
  }
  if (place::MetricUsesVariance(metric) && !query_embeddings.variance.empty()) {
    const int h = query_embeddings.views, d = query_embeddings.dim;
    r.query_uncertainty.resize(query_embeddings.rows);
    for (int64_t q = 0; q < query_embeddings.rows; ++q) {
      const float* v = query_embeddings.variance.data() + (q * h) * d;  // view 0: as driven
      r.query_uncertainty[q] = static_cast<float>(place::MeanVariance(v, d));
    }
  }
  r.evaluation = Evaluate(r.input(), options);
  r.seconds = SecondsSince(t0);
  return r;
}

std::string DescribeVariances(const ForayEmbeddings& e, float variance_floor) {
  if (e.variance.empty()) return "";
  // A strided sample keeps this cheap on large forays.
  std::vector<float> v;
  const size_t step = std::max<size_t>(1, e.variance.size() / 200000);
  for (size_t k = 0; k < e.variance.size(); k += step) v.push_back(e.variance[k]);
  std::sort(v.begin(), v.end());
  const size_t below = std::lower_bound(v.begin(), v.end(), variance_floor) - v.begin();
  char buf[200];
  std::snprintf(buf, sizeof buf,
                "family variance: median %.3g, 10th pct %.3g, 90th pct %.3g, %.1f%% below floor",
                v[v.size() / 2], v[v.size() / 10], v[v.size() * 9 / 10], 100.0 * below / v.size());
  return buf;
}

absl::StatusOr<std::vector<MethodResult>> EvaluateModel(const radar::Foray& map,
                                                        const radar::Foray& query,
                                                        model::Embedder& embedder,
                                                        const std::vector<NamedMetric>& metrics,
                                                        const EmbedForayOptions& embed_options,
                                                        const EvalOptions& options,
                                                        ForayEmbeddings* map_embeddings) {
  if (auto s = RequireGroundTruth(map); !s.ok()) return s;
  if (auto s = RequireGroundTruth(query); !s.ok()) return s;
  const auto t0 = std::chrono::steady_clock::now();
  EmbedForayOptions eo = embed_options;
  eo.deterministic_only = std::none_of(metrics.begin(), metrics.end(), [](const NamedMetric& m) {
    return place::MetricUsesVariance(m.metric);
  });
  eo.label = "embed map";
  eo.search = {};  // places as driven; only queries search over views
  auto me = EmbedForay(map, embedder, eo);
  if (!me.ok()) return me.status();
  eo.label = "embed query";
  eo.search = embed_options.search;
  // Seeded runs: different dropout masks from the map's (content seeds differ anyway).
  if (eo.seed != 0) eo.seed = embed_options.seed + 1000003;
  auto qe = EmbedForay(query, embedder, eo);
  if (!qe.ok()) return qe.status();
  const double embed_seconds = SecondsSince(t0);
  std::vector<MethodResult> out;
  for (const NamedMetric& m : metrics) {
    auto r = EvaluateEmbeddings(map, query, *me, *qe, m.metric, m.name, options,
                                m.variance_floor, m.variance_prior_samples,
                                m.normalize_variance_scale);
    if (!r.ok()) return r.status();
    r->seconds += embed_seconds;
    out.push_back(std::move(*r));
  }
  if (map_embeddings != nullptr) *map_embeddings = std::move(*me);
  return out;
}

absl::StatusOr<MethodResult> EvaluateScanContext(const radar::Foray& map,
                                                 const radar::Foray& query,
                                                 const baseline::ScanContextOptions& sc,
                                                 const EvalOptions& options,
                                                 const std::string& name, int threads,
                                                 bool show_progress) {
  if (auto s = RequireGroundTruth(map); !s.ok()) return s;
  if (auto s = RequireGroundTruth(query); !s.ok()) return s;
  const auto t0 = std::chrono::steady_clock::now();
  auto map_sc = ScanContextForay(map, sc, threads, show_progress);
  if (!map_sc.ok()) return map_sc.status();
  auto query_sc = ScanContextForay(query, sc, threads, show_progress);
  if (!query_sc.ok()) return query_sc.status();
  MethodResult r = Skeleton(map, query, name, "scancontext");
  baseline::ScanContextOptions o = sc;
  o.threads = threads;
  r.distances = baseline::ScanContextMatrix(*query_sc, *map_sc, o);
  r.evaluation = Evaluate(r.input(), options);
  r.seconds = SecondsSince(t0);
  return r;
}

absl::Status RerankWithScanContext(const radar::Foray& map, const radar::Foray& query,
                                   const ScanContextRerankOptions& rerank,
                                   const EvalOptions& options, MethodResult* r,
                                   bool show_progress) {
  const auto t0 = std::chrono::steady_clock::now();
  auto map_sc = ScanContextForay(map, rerank.descriptor, rerank.threads, show_progress);
  if (!map_sc.ok()) return map_sc.status();
  auto query_sc = ScanContextForay(query, rerank.descriptor, rerank.threads, show_progress);
  if (!query_sc.ok()) return query_sc.status();
  if (auto s = RerankWithScanContext(*query_sc, *map_sc, rerank, &r->distances); !s.ok()) {
    return s;
  }
  r->notes.push_back(absl::StrCat("re-ranked with Scan Context: each query's ",
                                  rerank.candidates, " nearest places, distance × exp(",
                                  rerank.weight, " · Scan Context distance), descriptors to ",
                                  rerank.descriptor.max_range_m > 0
                                      ? absl::StrCat(rerank.descriptor.max_range_m, " m")
                                      : std::string("the scan's full range")));
  r->evaluation = Evaluate(r->input(), options);
  r->seconds += SecondsSince(t0);
  return absl::OkStatus();
}

}  // namespace radarplace::eval
