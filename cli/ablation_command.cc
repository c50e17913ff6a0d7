// radarplace ablation: the paper's ablation on our data. Trains vR, vT, vTR and vTR2
// with the same seed and budget, evaluates each (cosine on deterministic embeddings),
// plus KL-vTR2 (MC-dropout families of the vTR2 model) and Scan Context, and writes
// OUT/ablation.md (the table), the bar charts, and every method's full evaluation in
// OUT/<method>/. Models go to OUT/models/<strategy>. The recipe options of `radarplace
// train` (lib/train/training_recipe.h: --defaults shipped|paper, head, offset,
// augmentation, cross-drive positives, one-foray batches, query search, validation) apply
// to every strategy alike, so the strategies can be compared under the shipped recipe
// (the default) as well as the paper's. With --resolutions of two or more pixel sizes,
// each strategy's model is a composite of one network per size (cli/ablation_models.h),
// as the shipped model is; --served-lateral gives the evaluated models the lateral
// search they are served with when they were trained without it.
//
//   radarplace ablation --train FORAY... --map FORAY --query FORAY --out DIR [--steps N]
//   radarplace ablation --recipe recipes/oxford.recipe --data-root DIR --out DIR
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "cli/ablation_models.h"
#include "cli/command.h"
#include "cli/experiment_inputs.h"
#include "cli/recipe_options.h"
#include "lib/common/arg_parser.h"
#include "lib/eval/report.h"
#include "lib/eval/run_method.h"
#include "lib/model/embedder.h"
#include "lib/radar/query_views.h"
#include "lib/train/trainer.h"

namespace radarplace::cli {
namespace {

int RunAblation(const std::vector<std::string>& args) {
  ArgParser parser("radarplace ablation",
                   "Train every batch strategy with one budget and compare them with KL and "
                   "Scan Context (the paper's ablation).");
  parser.List("train", "FORAY", "training forays (or from --recipe)")
      .Option("map", "FORAY", "map foray (or from --recipe)")
      .Option("query", "FORAY", "query foray (or from --recipe)")
      .Option("out", "DIR", "output folder", "", true)
      .Option("recipe", "FILE", "experiment recipe (recipes/*.recipe)")
      .Option("data-root", "DIR", "folder holding the recipe's forays")
      .List("strategies", "NAME", "strategies to train (default vR vT vTR vTR2)")
      .Option("preset", "NAME", "model preset: ring, lite or paper", "lite")
      .List("resolutions", "METRES",
            "metres per pixel of each strategy's networks (default: the preset's); two or more "
            "train one network per size (OUT/models/<strategy>-<size>m) and compose them into "
            "OUT/models/<strategy>, as the shipped model is made")
      .Option("served-lateral", "METRES",
              "lateral search written into every evaluated model's model.json (default: "
              "--query-lateral, which training validates with)")
      .List("val-map", "FORAY",
            "validation map forays of cities not trained on, one per --val-query foray")
      .List("val-query", "FORAY",
            "validation query forays, paired with --val-map: each model keeps its best weights")
      .Option("validate-every", "STEPS", "steps between validations (0: every epoch)", "0")
      .Option("epochs", "N", "epochs per strategy", "10")
      .Option("steps", "N", "steps per epoch (0: scans / batch)", "0")
      .Option("batch", "M", "instances per batch", "12")
      .Option("lr", "RATE", "Adam learning rate", "3e-4")
      .Option("seed", "N", "seed shared by every strategy (weights, batches, dropout)", "1")
      .Option("samples", "T", "MC-dropout samples for KL-vTR2 (0: the model's default)", "0")
      .Option("sc-candidates", "K", "Scan Context ring-key candidates, 0 = all (default 25)")
      .Option("device", "NAME", "cpu or cuda", "cpu")
      .Option("threads", "N", "libtorch intra-op threads (0: all cores)", "0")
      .Option("loader-threads", "N", "threads preparing training batches / decoding scans", "2")
      .Flag("reuse-models", "skip training a strategy whose OUT/models/<strategy> exists")
      .Flag("quiet", "no progress output");
  AddRecipeOptions(parser, /*with_strategy=*/false);
  if (auto exit_code = parser.ParseOrExitCode(args)) return *exit_code;

  ExperimentInputs in;
  std::string usage_error;
  absl::Status error;
  if (!ReadExperimentInputs(parser, /*with_train=*/true, &in, &usage_error, &error)) {
    return usage_error.empty() ? parser.Failure(error) : parser.UsageError(usage_error);
  }
  const std::vector<std::string>& train = in.train_dirs;
  const std::string &map_dir = in.map_dir, &query_dir = in.query_dir;
  const eval::EvalOptions& options = in.options;
  std::vector<std::string> strategies = parser.GetList("strategies");
  if (strategies.empty()) strategies = {"vR", "vT", "vTR", "vTR2"};
  auto epochs = parser.GetInt("epochs"), steps = parser.GetInt("steps"),
       batch = parser.GetInt("batch"), seed = parser.GetInt("seed"),
       samples = parser.GetInt("samples"), threads = parser.GetInt("threads"),
       loader = parser.GetInt("loader-threads"), validate_every = parser.GetInt("validate-every");
  auto lr = parser.GetDouble("lr");
  for (const auto* v : {&epochs, &steps, &batch, &seed, &samples, &threads, &loader,
                        &validate_every}) {
    if (!v->ok()) return parser.UsageError(v->status().message());
  }
  if (!lr.ok()) return parser.UsageError(lr.status().message());
  if (*epochs < 1) {  // every strategy's row would be the same untrained network
    return parser.UsageError(absl::StrCat("epochs: expected >= 1, got ", *epochs,
                                          " (radarplace train --epochs 0 writes the initial "
                                          "weights)"));
  }
  StrategyModelOptions model_options;
  model_options.reuse = parser.GetBool("reuse-models");
  for (const std::string& text : parser.GetList("resolutions")) {
    double r = 0;
    if (!absl::SimpleAtod(text, &r)) {
      return parser.UsageError(
          absl::StrCat("--resolutions: expected metres per pixel, got '", text, "'"));
    }
    model_options.resolutions.push_back(r);
  }
  if (parser.Has("served-lateral")) {
    auto lateral = parser.GetDouble("served-lateral");
    if (!lateral.ok()) return parser.UsageError(lateral.status().message());
    model_options.served_lateral_m = *lateral;
  }
  if (absl::Status s = CheckStrategyModelOptions(model_options, parser.Get("preset")); !s.ok()) {
    return parser.UsageError(s.message());
  }
  // The recipe every strategy shares: its defaults, then the options given.
  train::TrainOptions recipe_options;
  recipe_options.preset = parser.Get("preset");
  train::TrainingRecipe recipe;
  if (absl::Status s = ReadRecipeOptions(parser, "radarplace ablation", /*with_strategy=*/false,
                                         &recipe_options, &recipe);
      !s.ok()) {
    return parser.UsageError(s.message());
  }
  const bool quiet = parser.GetBool("quiet");
  const std::string out = parser.Get("out");
  const auto t0 = std::chrono::steady_clock::now();

  auto map = radar::Foray::Open(map_dir);
  if (!map.ok()) return parser.Failure(map.status());
  auto query = radar::Foray::Open(query_dir);
  if (!query.ok()) return parser.Failure(query.status());
  if (auto s = eval::RequireGroundTruth(*map); !s.ok()) return parser.Failure(s);
  if (auto s = eval::RequireGroundTruth(*query); !s.ok()) return parser.Failure(s);

  // Same seed, data and budget for every strategy: only the batch strategy differs.
  auto options_for = [&](const std::string& strategy) {
    train::TrainOptions o = recipe_options;
    o.train_forays = train;
    o.out_dir = out + "/models/" + strategy;
    o.strategy = strategy;
    o.epochs = static_cast<int>(*epochs);
    o.steps_per_epoch = static_cast<int>(*steps);
    o.batch = static_cast<int>(*batch);
    o.learning_rate = *lr;
    o.val_maps = parser.GetList("val-map");
    o.val_queries = parser.GetList("val-query");
    o.validate_every = static_cast<int>(*validate_every);
    o.seed = static_cast<uint64_t>(*seed);
    o.device = parser.Get("device");
    o.threads = static_cast<int>(*threads);
    o.loader_threads = static_cast<int>(*loader);
    o.show_progress = !quiet;
    return o;
  };
  for (const std::string& s : strategies) {  // fail fast, before hours of training
    if (absl::Status st = train::ValidateTrainOptions(options_for(s)); !st.ok()) {
      return st.code() == absl::StatusCode::kInvalidArgument ? parser.UsageError(st.message())
                                                             : parser.Failure(st);
    }
  }

  std::vector<eval::MethodResult> results;
  std::vector<std::string> training_lines;
  for (const std::string& strategy : strategies) {
    train::TrainOptions o = options_for(strategy);
    auto model_dir = MakeStrategyModel(o, model_options, &training_lines);
    if (!model_dir.ok()) return parser.Failure(model_dir.status());
    model::RuntimeOptions rt;
    rt.device = o.device;
    rt.threads = o.threads;
    auto embedder = model::LoadEmbedder(*model_dir, rt);
    if (!embedder.ok()) return parser.Failure(embedder.status());
    std::vector<eval::NamedMetric> metrics = {{place::Metric::kCosine, strategy}};
    if (strategy == "vTR2") metrics.push_back({place::Metric::kKl, "KL-vTR2"});
    eval::EmbedForayOptions eo;
    eo.samples = static_cast<int>(*samples);
    eo.search = eval::ServedQuerySearch((*embedder)->info());  // as the model is served
    training_lines.back() += absl::StrCat("; queries searched at ",
                                          radar::DescribeQuerySearch(eo.search), " (model.json)");
    eo.threads = static_cast<int>(*loader);
    eo.show_progress = !quiet;  // dropout masks from each scan's content, as the server
    std::fprintf(stderr, "== evaluating %s\n", strategy.c_str());
    auto evaluated = eval::EvaluateModel(*map, *query, **embedder, metrics, eo, options);
    if (!evaluated.ok()) return parser.Failure(evaluated.status());
    for (auto& r : *evaluated) results.push_back(std::move(r));
  }
  std::fprintf(stderr, "== evaluating Scan Context\n");
  baseline::ScanContextOptions sc;
  sc.num_candidates = in.sc_candidates;
  auto sc_result = eval::EvaluateScanContext(*map, *query, sc, options, "SC",
                                             static_cast<int>(*loader), !quiet);
  if (!sc_result.ok()) return parser.Failure(sc_result.status());
  results.push_back(std::move(*sc_result));

  std::vector<const eval::MethodResult*> pointers;
  for (const auto& r : results) {
    if (absl::Status s = eval::WriteEvalOutputs(r, out + "/" + r.name); !s.ok()) {
      return parser.Failure(s);
    }
    pointers.push_back(&r);
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::string preamble = absl::StrCat(
      in.recipe_name.empty() ? "" : absl::StrCat("Recipe: ", in.recipe_name, "\n\n"),
      "- map: `", map_dir, "` (", map->size(), " scans)\n- query: `", query_dir, "` (",
      query->size(), " scans)\n- train: ", train.size(), " forays (",
      absl::StrJoin(train, ", "), ")\n- budget per strategy: preset ", parser.Get("preset"),
      ", ", *epochs, " epochs × ", *steps == 0 ? std::string("a full pass") : absl::StrCat(*steps, " steps"),
      ", batch ", *batch, ", lr ", *lr, ", seed ", *seed, "\n",
      model_options.resolutions.size() < 2
          ? std::string()
          : absl::StrCat("- each strategy's model: a composite of one network per pixel size (",
                         absl::StrJoin(model_options.resolutions, ", "),
                         " m/px), each trained on this budget\n"),
      model_options.served_lateral_m
          ? absl::StrCat("- models evaluated with a lateral search of ",
                         *model_options.served_lateral_m, " m (trained with ",
                         recipe_options.query_lateral_m, " m)\n")
          : std::string(),
      "- ", DescribeRecipe(recipe, recipe_options), ", queries searched at ",
      radar::DescribeQuerySearch({recipe_options.query_headings, recipe_options.query_lateral_m}),
      " (trained models; each model is evaluated at its model.json's query search, listed below)\n",
      "- strategies use cosine distance on deterministic embeddings; KL-vTR2 uses KL(query‖map) "
      "on MC-dropout families of the vTR2 model; SC is Scan Context with ", in.sc_candidates,
      " ring-key candidates (others never retrieved)\n",
      "- total time ", static_cast<int>(seconds), " s\n\nTraining:\n\n",
      absl::StrJoin(training_lines, "\n"), "\n");
  if (absl::Status s = eval::WriteAblationOutputs(pointers, out, preamble); !s.ok()) {
    return parser.Failure(s);
  }
  std::printf("%s\n", eval::MetricsTable(pointers, options.recall_at_n_boundary_m).c_str());
  std::printf("wrote %s/ablation.md, bar charts and per-method folders\n", out.c_str());
  return 0;
}

}  // namespace
}  // namespace radarplace::cli

RADARPLACE_COMMAND(ablation, "ablation",
                   "train vR/vT/vTR/vTR2 on one budget; compare with KL-vTR2 and Scan Context",
                   radarplace::cli::RunAblation);
