// radarplace train: unsupervised training of the embedding network from radar forays
// (paper §III), writing a model folder that `LoadEmbedder` and the servers read.
#include <algorithm>
#include <cstdio>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "cli/command.h"
#include "cli/recipe_options.h"
#include "lib/common/arg_parser.h"
#include "lib/train/held_out_validation.h"
#include "lib/train/trainer.h"
#include "lib/train/validation.h"

namespace radarplace::cli {
namespace {

// No pair given: hold a drive out of training instead, so the run is still validated
// and its starting weights still compete (held_out_validation.h). Says what it chose, or
// (unless quiet) why it chose nothing. Errors: a training foray that does not open.
absl::Status HoldOutValidationDrive(train::TrainOptions* o, bool quiet) {
  std::string why_not;
  auto held_out = train::ChooseHeldOutValidation(o->train_forays, &why_not);
  if (!held_out.ok()) return held_out.status();
  if (!held_out->has_value()) {
    if (!quiet) {
      std::fprintf(stderr,
                   "radarplace train: no validation pair (%s): the model folder will hold the "
                   "last step's weights\n",
                   why_not.c_str());
    }
    return absl::OkStatus();
  }
  const train::HeldOutValidation& h = **held_out;
  o->train_forays.erase(std::remove(o->train_forays.begin(), o->train_forays.end(), h.query),
                        o->train_forays.end());
  std::string against;
  for (const train::HeldOutMap& m : h.maps) {
    o->val_maps.push_back(m.dir);
    o->val_queries.push_back(h.query);
    absl::StrAppend(&against, against.empty() ? "" : ", ", m.dir, " (", m.near_scans, ")");
  }
  o->validation_maps_trained = true;
  std::fprintf(stderr,
               "radarplace train: no --val-map given: %s is held out of training as the "
               "validation query, scored against %s: the maps, which train, with how many of "
               "its %lld scans lie within %.0f m of each; --no-hold-out trains on every foray, "
               "unvalidated\n",
               h.query.c_str(), against.c_str(), static_cast<long long>(h.query_scans),
               train::kHeldOutBoundaryM);
  return absl::OkStatus();
}

int RunTrain(const std::vector<std::string>& args) {
  ArgParser parser("radarplace train",
                   "Trains the radar embedding network without labels from the temporal order "
                   "of radar forays (Ye et al.'s instance loss; batch strategies vR, vT, vTR, "
                   "vTR2). DIR receives model.json, weights.pt, train_log.csv, loss_curve.png "
                   "and checkpoint/.");
  parser.List("train", "FORAY", "training forays (Oxford or MulRan layout)", true)
      .Option("out", "DIR", "output model folder", "", true)
      .Option("preset", "NAME", "ring (heading-invariant polar trunk, W=128, 1 m/px, d=256), lite "
                                "(W=128, 1 m/px, d=256) or paper (VGG-19, W=256, 0.5 m/px, "
                                "d=4096)", "lite")
      .Option("backbone", "NAME", "vgg19, resnet152, lite or ring (default: the preset's)")
      .Option("width", "PIXELS", "Cartesian image side W (default: the preset's)")
      .Option("resolution", "METRES", "metres per pixel (default: the preset's)")
      .Option("dim", "D", "embedding size d (default: the preset's)")
      .Option("dropout", "P", "dropout probability of the head (default: the preset's, lite 0.1, "
                              "paper 0.5)")
      .Option("epochs", "N", "epochs (0: write the initial weights untrained, the baseline)", "10")
      .Option("steps", "N", "steps per epoch (0: scans / batch)", "0")
      .Option("batch", "M", "instances per batch (2M images per step)", "12")
      .Option("lr", "RATE", "Adam learning rate", "3e-4")
      .Option("temperature", "TAU", "instance-loss temperature", "0.1")
      .Option("d-min", "SECONDS", "positive window (vT/vTR) and nearest partner (vTR2)", "2")
      .Option("d-max", "SECONDS", "farthest vTR2 partner", "6")
      .Option("device", "NAME", "cpu or cuda", "cpu")
      .Option("threads", "N", "libtorch intra-op threads (0: all cores)", "0")
      .Option("loader-threads", "N", "threads preparing batches in the background", "2")
      .Option("cache-mb", "MB",
              "decoded scans kept in memory (-1: every training scan, at most half of "
              "this machine's memory; 0: decode every use)",
              "-1")
      .Option("seed", "N", "random seed (weights, batches, dropout)", "1")
      .List("val-map", "FORAY",
            "held-out map forays of cities not trained on, one per --val-query foray")
      .List("val-query", "FORAY",
            "held-out query forays, paired with --val-map in order: Recall@1 pooled over the "
            "pairs, logged, best weights kept")
      .Option("validate-every", "STEPS", "steps between validations (0: every epoch)", "0")
      .Flag("no-hold-out",
            "without --val-map, train on every foray, unvalidated (by default, when 3 or more "
            "training forays have ground truth, the one another of them covers best is held "
            "out of training as the validation query, scored against the drives that cover "
            "it as maps, which still train)")
      .Flag("no-initial-candidate",
            "keep the best validated step even where the starting weights scored higher (by "
            "default they compete, so a run that only lost ground on the validation pair "
            "writes its starting weights and says so)")
      .Option("served-lateral", "METRES",
              "lateral search the finished model.json records, when the model is served with "
              "another one than --query-lateral, which validation uses (default: the same)")
      .Option("init-from", "MODEL_DIR",
              "start from this model's weights (fine-tuning); its network must be this run's")
      .Option("look-alike-share", "P",
              "share of each batch drawn as look-alikes: scans the starting weights embed near "
              "an instance although they lie far from it (needs ground-truth poses; 0: off)",
              "0")
      .Option("look-alike-separation", "METRES", "nearest a look-alike may lie", "100")
      .Option("look-alikes-per-scan", "K", "look-alikes kept per scan", "8")
      .Flag("resume", "continue from DIR/checkpoint if it exists")
      .Flag("quiet", "no progress output");
  AddRecipeOptions(parser, /*with_strategy=*/true);
  if (auto exit_code = parser.ParseOrExitCode(args)) return *exit_code;
  train::TrainOptions o;
  o.train_forays = parser.GetList("train");
  o.out_dir = parser.Get("out");
  o.preset = parser.Get("preset");
  o.backbone = parser.Get("backbone");
  train::TrainingRecipe recipe;
  if (absl::Status s = ReadRecipeOptions(parser, "radarplace train", /*with_strategy=*/true, &o,
                                         &recipe);
      !s.ok()) {
    return parser.UsageError(s.message());
  }
  o.init_from = parser.Get("init-from");
  o.val_maps = parser.GetList("val-map");
  o.val_queries = parser.GetList("val-query");
  o.initial_candidate = !parser.GetBool("no-initial-candidate");
  const bool quiet = parser.GetBool("quiet");
  if (o.val_maps.empty() && o.val_queries.empty() && !parser.GetBool("no-hold-out")) {
    if (absl::Status held = HoldOutValidationDrive(&o, quiet); !held.ok()) {
      return parser.Failure(held);
    }
  }
  o.resume = parser.GetBool("resume");
  o.show_progress = !quiet;
  o.device = parser.Get("device");
  // Numeric options: each parse error names its option.
  struct IntOpt { const char* name; int* out; };
  struct RealOpt { const char* name; double* out; };
  int64_t seed = 1;
  for (IntOpt opt : {IntOpt{"epochs", &o.epochs}, IntOpt{"steps", &o.steps_per_epoch},
                     IntOpt{"batch", &o.batch}, IntOpt{"threads", &o.threads},
                     IntOpt{"loader-threads", &o.loader_threads}, IntOpt{"width", &o.width},
                     IntOpt{"dim", &o.dim}, IntOpt{"validate-every", &o.validate_every},
                     IntOpt{"cache-mb", &o.cache_mb},
                     IntOpt{"look-alikes-per-scan", &o.look_alikes.per_scan}}) {
    if (parser.Get(opt.name).empty()) continue;
    auto v = parser.GetInt(opt.name);
    if (!v.ok()) return parser.UsageError(v.status().message());
    *opt.out = static_cast<int>(*v);
  }
  for (RealOpt opt : {RealOpt{"lr", &o.learning_rate}, RealOpt{"temperature", &o.temperature},
                      RealOpt{"d-min", &o.d_min_s}, RealOpt{"d-max", &o.d_max_s},
                      RealOpt{"dropout", &o.dropout}, RealOpt{"resolution", &o.metres_per_pixel},
                      RealOpt{"look-alike-share", &o.look_alikes.share},
                      RealOpt{"look-alike-separation", &o.look_alikes.min_separation_m}}) {
    if (parser.Get(opt.name).empty()) continue;
    auto v = parser.GetDouble(opt.name);
    if (!v.ok()) return parser.UsageError(v.status().message());
    *opt.out = *v;
  }
  if (auto v = parser.GetInt("seed"); !v.ok()) {
    return parser.UsageError(v.status().message());
  } else {
    seed = *v;
  }
  o.seed = static_cast<uint64_t>(seed);
  if (parser.Has("served-lateral")) {
    auto v = parser.GetDouble("served-lateral");
    if (!v.ok()) return parser.UsageError(v.status().message());
    o.served_lateral_m = *v;
  }

  if (absl::Status s = train::ValidateTrainOptions(o); !s.ok()) {
    return s.code() == absl::StatusCode::kInvalidArgument ? parser.UsageError(s.message())
                                                          : parser.Failure(s);
  }
  if (!quiet) {
    std::fprintf(stderr, "radarplace train: %s %s\n", o.strategy.c_str(),
                 DescribeRecipe(recipe, o).c_str());
  }
  auto result = train::Train(o);
  if (!result.ok() && o.validation_maps_trained && o.resume &&
      result.status().code() == absl::StatusCode::kFailedPrecondition) {
    // A run started with every drive (before the hold-out, or with --no-hold-out) has
    // other forays in its checkpoint than this one, which held a drive out.
    return parser.Failure(absl::FailedPreconditionError(absl::StrCat(
        result.status().message(), "; this run held ", o.val_queries.front(),
        " out of training: if the checkpoint's run trained on it, resume with --no-hold-out")));
  }
  if (!result.ok()) return parser.Failure(result.status());
  std::printf("model:        %s (id %s)\n", result->model_dir.c_str(), result->model_id.c_str());
  if (result->steps_done == 0) {
    std::printf("untrained:    the initial weights of seed %llu, no step taken\n",
                static_cast<unsigned long long>(o.seed));
  } else {
    std::printf("epochs:       %d (%lld steps)\n", result->epochs_done,
                static_cast<long long>(result->steps_done));
    std::string losses;
    for (double l : result->epoch_losses) losses += absl::StrFormat(" %.4f", l);
    std::printf("epoch losses:%s\n", losses.c_str());
    std::printf("throughput:   %.1f images/s through the network\n", result->scans_per_second);
  }
  std::printf("wall time:    %.1f s\n", result->seconds);
  if (result->best_step >= 0) {
    std::printf("validation:   best %s at step %lld of %d validations; the model folder holds "
                "those weights\n",
                train::DescribeScore(result->kept_score).c_str(),
                static_cast<long long>(result->best_step + 1), result->validations);
  }
  if (result->kept_initial) {
    std::printf("validation:   the starting weights scored best (%s; no validated step beat "
                "them, of %d): the model folder holds them, unchanged by this run\n",
                train::DescribeScore(result->kept_score).c_str(), result->validations);
  } else if (result->initial) {  // scored only where a validation pair was given
    std::printf("%s initial weights %s\n", result->best_step >= 0 ? "             " : "validation:  ",
                train::DescribeScore(*result->initial).c_str());
  }
  if (result->cache_hits + result->cache_misses > 0) {
    std::printf("scan cache:   %.0f MiB budget, %.1f%% of %lld scan reads served from memory\n",
                result->cache_budget_bytes / 1048576.0,
                100.0 * result->cache_hits / (result->cache_hits + result->cache_misses),
                static_cast<long long>(result->cache_hits + result->cache_misses));
  }
  return 0;
}

}  // namespace
}  // namespace radarplace::cli

RADARPLACE_COMMAND(train, "train", "train the embedding network from radar forays (no labels)",
                   radarplace::cli::RunTrain);
