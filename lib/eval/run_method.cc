#include "lib/eval/run_method.h"

#include <algorithm>
#include <chrono>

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
                                                const EvalOptions& options) {
  if (auto s = RequireGroundTruth(map); !s.ok()) return s;
  if (auto s = RequireGroundTruth(query); !s.ok()) return s;
  if (map_embeddings.rows != static_cast<int64_t>(map.size()) ||
      query_embeddings.rows != static_cast<int64_t>(query.size())) {
    return absl::InvalidArgumentError(absl::StrCat(
        "evaluation: embeddings (", query_embeddings.rows, " query, ", map_embeddings.rows,
        " map) do not match the forays (", query.size(), ", ", map.size(), " scans)"));
  }
  const auto t0 = std::chrono::steady_clock::now();
  MethodResult r = Skeleton(map, query, name, place::MetricName(metric));
  if (auto s = place::DistanceMatrix(metric, query_embeddings.View(metric),
                                     map_embeddings.View(metric), &r.distances);
      !s.ok()) {
    return s;
  }
  r.evaluation = Evaluate(r.input(), options);
  r.seconds = SecondsSince(t0);
  return r;
}

absl::StatusOr<std::vector<MethodResult>> EvaluateModel(const radar::Foray& map,
                                                        const radar::Foray& query,
                                                        model::Embedder& embedder,
                                                        const std::vector<NamedMetric>& metrics,
                                                        const EmbedForayOptions& embed_options,
                                                        const EvalOptions& options) {
  if (auto s = RequireGroundTruth(map); !s.ok()) return s;
  if (auto s = RequireGroundTruth(query); !s.ok()) return s;
  const auto t0 = std::chrono::steady_clock::now();
  EmbedForayOptions eo = embed_options;
  eo.deterministic_only = std::none_of(metrics.begin(), metrics.end(), [](const NamedMetric& m) {
    return place::MetricUsesVariance(m.metric);
  });
  eo.label = "embed map";
  auto me = EmbedForay(map, embedder, eo);
  if (!me.ok()) return me.status();
  eo.label = "embed query";
  eo.seed = embed_options.seed + 1000003;  // different dropout masks from the map's
  auto qe = EmbedForay(query, embedder, eo);
  if (!qe.ok()) return qe.status();
  const double embed_seconds = SecondsSince(t0);
  std::vector<MethodResult> out;
  for (const NamedMetric& m : metrics) {
    auto r = EvaluateEmbeddings(map, query, *me, *qe, m.metric, m.name, options);
    if (!r.ok()) return r.status();
    r->seconds += embed_seconds;
    out.push_back(std::move(*r));
  }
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

}  // namespace radarplace::eval
