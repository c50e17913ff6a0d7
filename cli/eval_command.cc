// radarplace eval: score one place-recognition method on a map and a query foray with
// the paper's metrics, and write metrics.json, matches.csv, the figures and report.md.
//
// A stable contract (scripted by other tools):
//   radarplace eval --map FORAY --query FORAY
//                   --method kl|cosine|l2|symmetric_kl|expected_cosine|scancontext
//                   [--model DIR] [--samples T] --out DIR
// or with the forays and settings from a recipe:
//   radarplace eval --recipe recipes/oxford.recipe --data-root DIR --method ... --out DIR
// Sequence methods: `--sequence` runs the per-trajectory filter on the method's distances
// (OUT holds the filter's result, OUT/single the method's own); `--method seqslam --base
// METHOD` runs SeqSLAM over METHOD's distance matrix (OUT/single likewise).
#include <cmath>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "cli/command.h"
#include "cli/experiment_inputs.h"
#include "lib/baseline/scan_context.h"
#include "lib/common/arg_parser.h"
#include "lib/eval/combined_ranking.h"
#include "lib/eval/miss_breakdown.h"
#include "lib/eval/report.h"
#include "lib/eval/run_method.h"
#include "lib/eval/scan_context_rerank.h"
#include "lib/eval/sequence_eval.h"
#include "lib/radar/foray_odometry.h"
#include "lib/radar/query_views.h"
#include "lib/model/default_model.h"
#include "lib/model/embedder.h"

namespace radarplace::cli {
namespace {

void PrintSummary(const eval::MethodResult& r) {
  const eval::Evaluation& e = r.evaluation;
  const double b = e.options.recall_at_n_boundary_m;
  std::printf("%s on %zu queries × %zu map scans (%.1f s)\n", r.name.c_str(), r.query_poses.size(),
              r.map_poses.size(), r.seconds);
  for (eval::Category c : eval::kAllCategories) {
    const eval::RecallAtNResult* rn = e.RecallN(c);
    const eval::PrSummary* pr = e.Pr(c, b);
    if (rn == nullptr || pr == nullptr) continue;
    std::printf("  %-3s Recall@1 %6.2f%%  Recall@25 %6.2f%%  (%lld queries)  F1 %.3f  AUC %.3f\n",
                eval::CategoryName(c), 100 * rn->recall.front(), 100 * rn->recall.back(),
                static_cast<long long>(rn->num_queries), pr->f1, pr->auc);
    const eval::MissBreakdown m = eval::BreakDownMisses(r.input(), c, e.options);
    if (m.misses == 0) continue;
    // `all` masks nothing, so none of its misses can be answered by another category.
    const std::string other =
        c == eval::Category::kAll
            ? ""
            : absl::StrCat(m.answered_by_other_category, " answered by a pass of the other "
                                                         "category, ");
    std::printf("      %lld misses: %s%lld within %g m, %lld farther\n",
                static_cast<long long>(m.misses), other.c_str(),
                static_cast<long long>(m.answer_near), 2 * b,
                static_cast<long long>(m.answer_far));
  }
}

int RunEval(const std::vector<std::string>& args) {
  ArgParser parser("radarplace eval",
                   "Evaluate a place-recognition method (paper metrics, figures, report).");
  parser.Option("map", "FORAY", "map foray (or from --recipe)")
      .Option("query", "FORAY", "query foray (or from --recipe)")
      .Option("method", "NAME", place::MetricNames(", ") + ", scancontext or seqslam", "", true)
      .Option("base", "NAME", "seqslam: the method whose distance matrix it searches", "kl")
      .Option("model", "DIR", "trained model folder (all methods but scancontext; default: the "
                              "shipped model, $RADARPLACE_MODEL_DIR or models/default)")
      .Option("samples", "T", "MC-dropout samples per family (0: the model's default)", "0")
      .Flag("closed-form",
            "families in closed form (exact variances, no sampling), whatever the model's "
            "default; projection-head networks only")
      .Option("out", "DIR", "output folder", "", true)
      .Option("name", "TEXT", "method name in tables and legends (default: the method)")
      .Option("recipe", "FILE", "experiment recipe (recipes/*.recipe) giving forays and settings")
      .Option("data-root", "DIR", "folder holding the recipe's forays")
      .List("boundaries", "METRES", "precision-recall boundaries (default 25 50)")
      .Option("recall-boundary", "METRES", "Recall@N boundary (default 25)")
      .Option("rpt-max-heading", "DEGREES", "rpt/rev split on heading difference (default 90)")
      .Option("sc-candidates", "K", "Scan Context ring-key candidates, 0 = all (default 25)")
      .Option("rerank-sc", "K",
              "re-rank each query's K nearest places by the method with Scan Context (0: off)",
              "0")
      .Option("rerank-weight", "W",
              "--rerank-sc: a shortlisted place's distance × exp(W · its Scan Context distance)",
              "8")
      .Option("rerank-range", "METRES",
              "--rerank-sc: describe scans to this range (0: the whole scan; default: as far "
              "as the model's image reaches, as the server does)")
      .Option("combine-model", "DIR",
              "also rank with this second model (its own query search) and mix the two "
              "distances, each divided by its median nearest distance")
      .Option("combine-weight", "W", "--combine-model: the second model's share in [0, 1]",
              "0.5")
      .Option("variance-floor", "V", "lower clamp of family variances in KL", "1e-6")
      .Option("variance-prior-samples", "NU",
              "KL: shrink each family's variances toward its mean variance by NU "
              "pseudo-samples before the floor (0: raw variances)",
              "0")
      .Flag("normalize-variance-scale",
            "KL: bring every family's variances to one overall scale (the map's "
            "geometric-mean variance), keeping their shape across dimensions")
      .Option("batch", "N", "scans per model call", "16")
      .Option("headings", "H", "heading search: each query tried as driven (1), also turned "
                               "180° (2) or at every quarter turn (4); nearest counts (0: the model's "
                               "query_headings)", "0")
      .Option("lateral", "METRES", "lateral search: each query heading also tried as seen from "
                                   "this far to either side, a lane's width; nearest counts "
                                   "(default: the model's query_lateral_m; 0: off)")
      .Option("threads", "N", "decode/describe worker threads", "2")
      .Option("model-threads", "N", "libtorch intra-op threads (0: all cores)", "0")
      .Option("device", "NAME", "cpu or cuda", "cpu")
      .Option("seed", "N", "dropout masks: 0 = from each scan's content, as the server; N = seeded per batch", "0")
      .Flag("sequence", "run the sequence filter on the method's distances (OUT/single: without)")
      .Option("sequence-motion", "SOURCE", "sequence: what moves the belief between scans: radar "
              "(odometry estimated from consecutive query scans, as the map service does for "
              "streams without odometry), timestamps (a speed range only) or truth (the query's "
              "ground-truth odometry)", "radar")
      .Flag("sequence-odometry", "sequence: the same as --sequence-motion truth")
      .Option("sequence-accept", "C", "sequence: accept estimates with confidence >= C", "0.9")
      .Option("seqslam-window", "N", "seqslam: query scans per sequence", "16")
      .Option("seqslam-min-velocity", "V", "seqslam: slowest map scans per query scan", "0.4")
      .Option("seqslam-max-velocity", "V", "seqslam: fastest map scans per query scan", "2.0")
      .Flag("quiet", "no progress output");
  if (auto exit_code = parser.ParseOrExitCode(args)) return *exit_code;

  ExperimentInputs in;
  std::string usage_error;
  absl::Status error;
  if (!ReadExperimentInputs(parser, /*with_train=*/false, &in, &usage_error, &error)) {
    return usage_error.empty() ? parser.Failure(error) : parser.UsageError(usage_error);
  }
  const std::string &map_dir = in.map_dir, &query_dir = in.query_dir;
  eval::EvalOptions& options = in.options;
  if (parser.Has("boundaries")) {
    options.boundaries_m.clear();
    for (const std::string& v : parser.GetList("boundaries")) {
      double b;
      if (!absl::SimpleAtod(v, &b) || !(b > 0)) {
        return parser.UsageError("--boundaries: expected metres > 0, got '" + v + "'");
      }
      options.boundaries_m.push_back(b);
    }
  }
  for (const auto& [flag, field] : {std::pair{"recall-boundary", &options.recall_at_n_boundary_m},
                                    std::pair{"rpt-max-heading", &options.rpt_max_heading_deg}}) {
    if (!parser.Has(flag)) continue;
    auto v = parser.GetDouble(flag);
    if (!v.ok() || !(*v > 0)) {
      return parser.UsageError(std::string("--") + flag + ": expected a positive number");
    }
    *field = *v;
  }
  auto samples = parser.GetInt("samples"), batch = parser.GetInt("batch"),
       threads = parser.GetInt("threads"), model_threads = parser.GetInt("model-threads"),
       seed = parser.GetInt("seed"), headings = parser.GetInt("headings");
  for (const auto* v : {&samples, &batch, &threads, &model_threads, &seed, &headings}) {
    if (!v->ok()) return parser.UsageError(v->status().message());
  }
  if (*headings != 0 && !model::ValidQueryHeadings(static_cast<int>(*headings))) {
    return parser.UsageError("--headings: expected 0, 1, 2 or 4, got " + std::to_string(*headings));
  }
  std::optional<double> lateral;  // absent: the model's
  if (parser.Has("lateral")) {
    auto v = parser.GetDouble("lateral");
    if (!v.ok() || !(*v >= 0) || !std::isfinite(*v)) {
      return parser.UsageError("--lateral: expected a distance >= 0 in metres, got " +
                               parser.Get("lateral"));
    }
    lateral = *v;
  }
  if (*samples < 0 || *batch < 1 || *threads < 1 || *model_threads < 0) {
    return parser.UsageError("--samples ≥ 0, --batch ≥ 1, --threads ≥ 1, --model-threads ≥ 0");
  }
  if (parser.GetBool("closed-form") && *samples > 0) {
    return parser.UsageError("--closed-form families take no --samples (got " +
                             std::to_string(*samples) + ")");
  }
  const bool quiet = parser.GetBool("quiet");
  const bool seqslam = parser.Get("method") == "seqslam";
  const bool sequence = parser.GetBool("sequence");
  if (sequence && parser.GetBool("normalize-variance-scale")) {
    return parser.UsageError(
        "--normalize-variance-scale: the sequence filter scores the raw families; "
        "leave out one of the two");
  }
  const std::string method = seqslam ? parser.Get("base") : parser.Get("method");
  if (seqslam && sequence) {
    return parser.UsageError("--sequence and --method seqslam are two methods; pick one");
  }
  if (seqslam && method == "seqslam") {
    return parser.UsageError("--base: expected the method SeqSLAM searches, got seqslam");
  }
  eval::ScanContextRerankOptions rerank;
  {
    auto k = parser.GetInt("rerank-sc");
    auto w = parser.GetDouble("rerank-weight");
    if (!k.ok() || *k < 0) return parser.UsageError("--rerank-sc: expected an integer >= 0");
    if (!w.ok() || !(*w >= 0) || !std::isfinite(*w)) {
      return parser.UsageError("--rerank-weight: expected a number >= 0");
    }
    rerank.candidates = static_cast<int>(*k);
    rerank.weight = *w;
    rerank.threads = static_cast<int>(*threads);
  }
  std::optional<double> rerank_range;  // default: the model's reach, known once it loads
  if (parser.Has("rerank-range")) {
    auto range = parser.GetDouble("rerank-range");
    if (!range.ok() || !(*range >= 0) || !std::isfinite(*range)) {
      return parser.UsageError("--rerank-range: expected metres >= 0");
    }
    rerank_range = *range;
  }
  auto combine_weight = parser.GetDouble("combine-weight");
  if (!combine_weight.ok() || !(*combine_weight >= 0 && *combine_weight <= 1)) {
    return parser.UsageError("--combine-weight: expected a share in [0, 1], got " +
                             parser.Get("combine-weight"));
  }
  if (parser.Has("combine-model") && (method == "scancontext" || sequence)) {
    return parser.UsageError(
        "--combine-model mixes two models' embedding distances; not with "
        "scancontext or --sequence (the filter scores one model's families)");
  }
  if (rerank.candidates > 0 && method == "scancontext") {
    return parser.UsageError(
        "--rerank-sc re-ranks an embedding method with Scan Context; not scancontext itself");
  }
  if (rerank.candidates > 0 && sequence) {
    return parser.UsageError(
        "--rerank-sc and --sequence: the sequence filter scores places from the "
        "embeddings, not the re-ranked matrix; pick one (SeqSLAM takes it)");
  }
  if (sequence && method == "scancontext") {
    return parser.UsageError(
        "--sequence calibrates from embeddings; use it with " + place::MetricNames(", "));
  }
  auto accept = parser.GetDouble("sequence-accept");
  if (!accept.ok() || !(*accept >= 0 && *accept <= 1)) {
    return parser.UsageError("--sequence-accept: expected a confidence in [0, 1]");
  }
  std::string motion = parser.Get("sequence-motion");
  if (parser.GetBool("sequence-odometry")) motion = "truth";
  if (motion != "radar" && motion != "timestamps" && motion != "truth") {
    return parser.UsageError("--sequence-motion: expected radar, timestamps or truth, got '" +
                             motion + "'");
  }
  sequence::SeqSlamOptions seqslam_options;
  {
    auto w = parser.GetInt("seqslam-window");
    auto lo = parser.GetDouble("seqslam-min-velocity"), hi = parser.GetDouble("seqslam-max-velocity");
    if (!w.ok() || *w < 1) return parser.UsageError("--seqslam-window: expected an integer >= 1");
    if (!lo.ok() || !hi.ok() || !(*lo >= 0 && *hi >= *lo)) {
      return parser.UsageError(
          "--seqslam-min-velocity/--seqslam-max-velocity: expected 0 <= min <= max");
    }
    seqslam_options.window = static_cast<int>(*w);
    seqslam_options.min_velocity = *lo;
    seqslam_options.max_velocity = *hi;
    seqslam_options.threads = static_cast<int>(*threads);
  }
  if (method != "scancontext") {
    if (auto metric = place::ParseMetric(method); !metric.ok()) {
      return parser.UsageError(std::string(metric.status().message()) + " (or scancontext)");
    }
  }

  auto map = radar::Foray::Open(map_dir);
  if (!map.ok()) return parser.Failure(map.status());
  auto query = radar::Foray::Open(query_dir);
  if (!query.ok()) return parser.Failure(query.status());

  absl::StatusOr<eval::MethodResult> result;
  eval::ForayEmbeddings map_embeddings;
  place::Metric metric_used = place::Metric::kKl;
  float floor_used = place::kDefaultVarianceFloor;
  double prior_used = 0;
  radar::CartesianGeometry model_geometry;  // the model's input images (radar odometry)
  if (method == "scancontext") {
    baseline::ScanContextOptions sc;
    sc.num_candidates = in.sc_candidates;
    result = eval::EvaluateScanContext(*map, *query, sc, options,
                                       parser.Has("name") ? parser.Get("name") : "SC",
                                       static_cast<int>(*threads), !quiet);
  } else {
    auto metric = place::ParseMetric(method);  // checked above
    model::RuntimeOptions rt;
    rt.device = parser.Get("device");
    rt.threads = static_cast<int>(*model_threads);
    const std::string model_dir = parser.Has("model") ? parser.Get("model") : model::DefaultModelDir();
    auto embedder = model::LoadEmbedder(model_dir, rt);
    if (!embedder.ok()) return parser.Failure(embedder.status());
    model_geometry.width = (*embedder)->info().width;
    model_geometry.metres_per_pixel = (*embedder)->info().metres_per_pixel;
    eval::EmbedForayOptions eo;
    eo.samples = static_cast<int>(*samples);
    eo.closed_form = parser.GetBool("closed-form");
    eo.batch_size = static_cast<int>(*batch);
    eo.search = eval::ServedQuerySearch((*embedder)->info());
    if (*headings != 0) eo.search.headings = static_cast<int>(*headings);
    if (lateral) eo.search.lateral_m = *lateral;
    if (auto s = radar::ValidateQuerySearch(eo.search, model_geometry.width,
                                            model_geometry.metres_per_pixel, "--lateral");
        !s.ok()) {
      return parser.UsageError(s.message());
    }
    eo.threads = static_cast<int>(*threads);
    eo.seed = static_cast<uint64_t>(*seed);
    eo.show_progress = !quiet;
    auto floor = parser.GetDouble("variance-floor");
    if (!floor.ok() || !(*floor > 0)) {
      return parser.UsageError("--variance-floor: expected a positive number");
    }
    auto prior = parser.GetDouble("variance-prior-samples");
    if (!prior.ok() || !(*prior >= 0) || !std::isfinite(*prior)) {
      return parser.UsageError("--variance-prior-samples: expected a number >= 0");
    }
    eval::NamedMetric named{*metric, parser.Has("name") ? parser.Get("name") : method,
                            static_cast<float>(*floor)};
    named.variance_prior_samples = *prior;
    named.normalize_variance_scale = parser.GetBool("normalize-variance-scale");

    auto results = eval::EvaluateModel(*map, *query, **embedder, {named}, eo, options,
                                       sequence ? &map_embeddings : nullptr);
    if (!results.ok()) return parser.Failure(results.status());
    result = std::move(results->front());
    if (parser.Has("combine-model")) {
      // The second model with the query search its model.json records.
      auto second = model::LoadEmbedder(parser.Get("combine-model"), rt);
      if (!second.ok()) return parser.Failure(second.status());
      eval::EmbedForayOptions eo2 = eo;
      eo2.search = eval::ServedQuerySearch((*second)->info());
      eval::NamedMetric named2 = named;
      named2.name = parser.Get("combine-model");
      auto other = eval::EvaluateModel(*map, *query, **second, {named2}, eo2, options);
      if (!other.ok()) return parser.Failure(other.status());
      if (auto s = eval::CombineRankings(other->front(), *combine_weight, options, &*result);
          !s.ok()) {
        return parser.Failure(s);
      }
    }
    metric_used = *metric;
    floor_used = named.variance_floor;
    prior_used = *prior;
  }
  if (!result.ok()) return parser.Failure(result.status());
  if (rerank.candidates > 0) {
    // The services' descriptor for this model, unless told another range.
    rerank.descriptor = baseline::ServiceScanContextOptions(model_geometry.width,
                                                            model_geometry.metres_per_pixel);
    if (rerank_range) rerank.descriptor.max_range_m = *rerank_range;
    if (auto s = eval::RerankWithScanContext(*map, *query, rerank, options, &*result, !quiet);
        !s.ok()) {
      return parser.Failure(s);
    }
  }
  const std::string out = parser.Get("out");
  if (!sequence && !seqslam) {
    if (absl::Status s = eval::WriteEvalOutputs(*result, out); !s.ok()) return parser.Failure(s);
    PrintSummary(*result);
    std::printf("wrote %s/{metrics.json,matches.csv,misses.csv,report.md,*.png}\n", out.c_str());
    return 0;
  }
  // Sequence methods: the method's own result beside them, in OUT/single.
  if (absl::Status s = eval::WriteEvalOutputs(*result, out + "/single"); !s.ok()) {
    return parser.Failure(s);
  }
  PrintSummary(*result);
  if (seqslam) {
    auto ss = eval::EvaluateSeqSlam(*result, seqslam_options, options);
    if (!ss.ok()) return parser.Failure(ss.status());
    if (absl::Status s = eval::WriteEvalOutputs(*ss, out); !s.ok()) return parser.Failure(s);
    PrintSummary(*ss);
  } else {
    std::vector<float> shrunk;  // the variances the method's KL used
    if (prior_used != 0 && place::MetricUsesVariance(metric_used)) {
      shrunk = map_embeddings.variance;
      if (absl::Status s = place::ShrinkFamilyVariances(shrunk.data(), map_embeddings.rows,
                                                        map_embeddings.dim,
                                                        map_embeddings.samples, prior_used);
          !s.ok()) {
        return parser.Failure(s);
      }
    }
    eval::SequenceEvalOptions so;
    so.odometry_from_ground_truth = motion == "truth";
    if (motion == "radar") {
      auto odometry = radar::ForayOdometry(*query, model_geometry, {}, static_cast<int>(*threads));
      if (!odometry.ok()) return parser.Failure(odometry.status());
      so.scan_odometry = std::move(*odometry);
    }
    so.accept_confidence = *accept;
    auto seq = eval::EvaluateSequence(
        *result,
        eval::EmbeddingTeachScorer(map_embeddings, metric_used, floor_used,
                                   shrunk.empty() ? nullptr : &shrunk),
        so, options);
    if (!seq.ok()) return parser.Failure(seq.status());
    if (absl::Status s = eval::WriteEvalOutputs(seq->result, out); !s.ok()) {
      return parser.Failure(s);
    }
    if (absl::Status s = eval::WriteSequenceCsv(*seq, out + "/sequence.csv"); !s.ok()) {
      return parser.Failure(s);
    }
    PrintSummary(seq->result);
    const eval::SequenceSummary& sm = seq->summary;
    std::printf("  accepted %.1f%% of scans at confidence >= %.2f, precision %.2f%%; "
                "%.1f places scored per scan, %lld global searches\n",
                100 * sm.acceptance(), sm.accept_confidence, 100 * sm.precision(),
                sm.mean_scored_places, static_cast<long long>(sm.global_searches));
  }
  std::printf("wrote %s/{metrics.json,matches.csv,misses.csv,report.md,*.png}%s and %s/single/\n",
              out.c_str(), sequence ? ", sequence.csv" : "", out.c_str());
  return 0;
}

}  // namespace
}  // namespace radarplace::cli

RADARPLACE_COMMAND(eval, "eval", "evaluate a method on map/query forays (paper metrics, figures)",
                   radarplace::cli::RunEval);
