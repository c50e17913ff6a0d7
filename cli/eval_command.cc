// radarplace eval: score one place-recognition method on a map and a query foray with
// the paper's metrics, and write metrics.json, matches.csv, the figures and report.md.
//
// A stable contract (scripted by other tools):
//   radarplace eval --map FORAY --query FORAY --method kl|cosine|l2|symmetric_kl|scancontext
//                   [--model DIR] [--samples T] --out DIR
// or with the forays and settings from a recipe:
//   radarplace eval --recipe recipes/oxford.recipe --data-root DIR --method ... --out DIR
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "absl/strings/numbers.h"
#include "cli/command.h"
#include "cli/experiment_inputs.h"
#include "lib/common/arg_parser.h"
#include "lib/eval/report.h"
#include "lib/eval/run_method.h"
#include "lib/model/embedder.h"

namespace radarplace::cli {
namespace {

int Fail(const absl::Status& s) {
  std::fprintf(stderr, "radarplace eval: %s\n", std::string(s.message()).c_str());
  return 1;
}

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
  }
}

int RunEval(const std::vector<std::string>& args) {
  ArgParser parser("radarplace eval",
                   "Evaluate a place-recognition method (paper metrics, figures, report).");
  parser.Option("map", "FORAY", "map foray (or from --recipe)")
      .Option("query", "FORAY", "query foray (or from --recipe)")
      .Option("method", "NAME", "kl, symmetric_kl, cosine, l2 or scancontext", "", true)
      .Option("model", "DIR", "trained model folder (all methods but scancontext)")
      .Option("samples", "T", "MC-dropout samples per family (0: the model's default)", "0")
      .Option("out", "DIR", "output folder", "", true)
      .Option("name", "TEXT", "method name in tables and legends (default: the method)")
      .Option("recipe", "FILE", "experiment recipe (recipes/*.recipe) giving forays and settings")
      .Option("data-root", "DIR", "folder holding the recipe's forays")
      .List("boundaries", "METRES", "precision-recall boundaries (default 25 50)")
      .Option("recall-boundary", "METRES", "Recall@N boundary (default 25)")
      .Option("rpt-max-heading", "DEGREES", "rpt/rev split on heading difference (default 90)")
      .Option("sc-candidates", "K", "Scan Context ring-key candidates, 0 = all (default 25)")
      .Option("variance-floor", "V", "lower clamp of family variances in KL", "1e-6")
      .Option("variance-prior-samples", "NU",
              "KL: shrink each family's variances toward its mean variance by NU "
              "pseudo-samples before the floor (0: raw variances)",
              "0")
      .Option("batch", "N", "scans per model call", "16")
      .Option("threads", "N", "decode/describe worker threads", "2")
      .Option("model-threads", "N", "libtorch intra-op threads (0: all cores)", "0")
      .Option("device", "NAME", "cpu or cuda", "cpu")
      .Option("seed", "N", "dropout masks: 0 = from each scan's content, as the server; N = seeded per batch", "0")
      .Flag("quiet", "no progress output");
  if (auto exit_code = parser.ParseOrExitCode(args)) return *exit_code;
  auto usage = [&](const std::string& msg) {
    std::fprintf(stderr, "radarplace eval: %s\n\n%s", msg.c_str(), parser.Usage().c_str());
    return 2;
  };

  ExperimentInputs in;
  std::string usage_error;
  absl::Status error;
  if (!ReadExperimentInputs(parser, /*with_train=*/false, &in, &usage_error, &error)) {
    return usage_error.empty() ? Fail(error) : usage(usage_error);
  }
  const std::string &map_dir = in.map_dir, &query_dir = in.query_dir;
  eval::EvalOptions& options = in.options;
  if (parser.Has("boundaries")) {
    options.boundaries_m.clear();
    for (const std::string& v : parser.GetList("boundaries")) {
      double b;
      if (!absl::SimpleAtod(v, &b) || !(b > 0)) return usage("--boundaries: expected metres > 0, got '" + v + "'");
      options.boundaries_m.push_back(b);
    }
  }
  for (const auto& [flag, field] : {std::pair{"recall-boundary", &options.recall_at_n_boundary_m},
                                    std::pair{"rpt-max-heading", &options.rpt_max_heading_deg}}) {
    if (!parser.Has(flag)) continue;
    auto v = parser.GetDouble(flag);
    if (!v.ok() || !(*v > 0)) return usage(std::string("--") + flag + ": expected a positive number");
    *field = *v;
  }
  auto samples = parser.GetInt("samples"), batch = parser.GetInt("batch"),
       threads = parser.GetInt("threads"), model_threads = parser.GetInt("model-threads"),
       seed = parser.GetInt("seed");
  for (const auto* v : {&samples, &batch, &threads, &model_threads, &seed}) {
    if (!v->ok()) return usage(std::string(v->status().message()));
  }
  if (*samples < 0 || *batch < 1 || *threads < 1 || *model_threads < 0) {
    return usage("--samples ≥ 0, --batch ≥ 1, --threads ≥ 1, --model-threads ≥ 0");
  }
  const bool quiet = parser.GetBool("quiet");
  const std::string method = parser.Get("method");
  if (method != "scancontext") {
    if (auto metric = place::ParseMetric(method); !metric.ok()) {
      return usage(std::string(metric.status().message()) + " (or scancontext)");
    }
    if (!parser.Has("model")) return usage("--method " + method + " needs --model DIR");
  }

  auto map = radar::Foray::Open(map_dir);
  if (!map.ok()) return Fail(map.status());
  auto query = radar::Foray::Open(query_dir);
  if (!query.ok()) return Fail(query.status());

  absl::StatusOr<eval::MethodResult> result;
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
    auto embedder = model::LoadEmbedder(parser.Get("model"), rt);
    if (!embedder.ok()) return Fail(embedder.status());
    eval::EmbedForayOptions eo;
    eo.samples = static_cast<int>(*samples);
    eo.batch_size = static_cast<int>(*batch);
    eo.threads = static_cast<int>(*threads);
    eo.seed = static_cast<uint64_t>(*seed);
    eo.show_progress = !quiet;
    auto floor = parser.GetDouble("variance-floor");
    if (!floor.ok() || !(*floor > 0)) return usage("--variance-floor: expected a positive number");
    auto prior = parser.GetDouble("variance-prior-samples");
    if (!prior.ok() || !(*prior >= 0) || !std::isfinite(*prior)) {
      return usage("--variance-prior-samples: expected a number >= 0");
    }
    eval::NamedMetric named{*metric, parser.Has("name") ? parser.Get("name") : method,
                            static_cast<float>(*floor)};
    named.variance_prior_samples = *prior;
    auto results = eval::EvaluateModel(*map, *query, **embedder, {named}, eo, options);
    if (!results.ok()) return Fail(results.status());
    result = std::move(results->front());
  }
  if (!result.ok()) return Fail(result.status());
  if (absl::Status s = eval::WriteEvalOutputs(*result, parser.Get("out")); !s.ok()) return Fail(s);
  PrintSummary(*result);
  std::printf("wrote %s/{metrics.json,matches.csv,report.md,*.png}\n", parser.Get("out").c_str());
  return 0;
}

}  // namespace
}  // namespace radarplace::cli

RADARPLACE_COMMAND(eval, "eval", "evaluate a method on map/query forays (paper metrics, figures)",
                   radarplace::cli::RunEval);
