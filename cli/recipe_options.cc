#include "cli/recipe_options.h"

#include "absl/strings/str_cat.h"

namespace radarplace::cli {

void AddRecipeOptions(ArgParser& parser, bool with_strategy) {
  parser.Option("defaults", "RECIPE",
                "where the options below take their defaults from: shipped (the recipe of the "
                "shipped model: vT, projection head, offset 3, cross-drive 5, augmentation, "
                "one-foray batches, 2 query headings, lateral 3.5) or paper (vTR2 and none of "
                "the additions). Default: paper with --preset paper, else shipped");
  if (with_strategy) {
    parser.Option("strategy", "NAME", "batch strategy: vR, vT, vTR or vTR2 (default: the recipe's)");
  }
  parser.Option("head", "NAME", "classifier (the paper's) or projection (default: the recipe's, "
                                "or the preset's under the paper recipe)")
      .Option("offset", "METRES", "positives also shifted by up to this much in x and y (lateral "
                                  "tolerance; 0: the paper's strategies; default: the recipe's)")
      .Option("cross-drive-radius", "METRES",
              "positives also drawn from other forays of the same folder whose ground-truth "
              "pose lies within this of the anchor's, turned to its heading (0: the paper's "
              "temporal positives only; default: the recipe's, which turns them off for forays "
              "without ground truth)")
      .Option("cross-drive-share", "P", "share of positives drawn from other drives (default 0.5)")
      .Option("weight-average", "DECAY",
              "validate and keep a moving average of the weights, updated every step with "
              "this decay in (0, 1), e.g. 0.998 for about the last 500 steps (0: off, the "
              "weights of one step; default 0)")
      .Option("family-loss", "W",
              "add W times a loss on the families: the instance loss on negative KL between "
              "the batch's closed-form MC-dropout families, so training shapes the variances "
              "KL ranks by (projection head only; 0: off, the default)")
      .Flag("family-loss-variances-only",
            "with --family-loss: detach the families' means in that loss, so it trains the "
            "network only through the variances and the embeddings only by the instance loss")
      .Flag("augment", "condition augmentation of every training image: gain within +-3 dB, "
                       "contrast within +-25 %, up to 6 occluders of 2-10 m (what differs "
                       "between two drives past one place; on in the shipped recipe)")
      .Flag("no-augment", "no condition augmentation")
      .Flag("one-foray-batches", "draw every batch from one foray (no place of two forays is "
                                 "its own negative; on in the shipped recipe)")
      .Flag("no-one-foray-batches", "draw batches across forays (the paper's sampling)")
      .Option("query-headings", "H",
              "headings a query is searched at, recorded in model.json and used by validation: "
              "1 (as driven), 2 (also turned 180 degrees) or 4 (every quarter turn); default: "
              "the recipe's")
      .Option("query-lateral", "METRES",
              "lateral search recorded in model.json and used by validation: each query "
              "heading also tried as seen from this far to either side, a lane's width "
              "(0: off; default: the recipe's)");
}

absl::Status ReadRecipeOptions(const ArgParser& parser, const std::string& program,
                               bool with_strategy, train::TrainOptions* o,
                               train::TrainingRecipe* recipe) {
  *recipe = train::DefaultTrainingRecipe(o->preset);
  if (const std::string name = parser.Get("defaults"); !name.empty()) {
    auto parsed = train::ParseTrainingRecipe(name);
    if (!parsed.ok()) {
      return absl::InvalidArgumentError(absl::StrCat(program, ": --", parsed.status().message()));
    }
    *recipe = *parsed;
  }
  train::ApplyTrainingRecipe(*recipe, o);
  if (with_strategy && !parser.Get("strategy").empty()) o->strategy = parser.Get("strategy");
  if (!parser.Get("head").empty()) o->head = parser.Get("head");
  for (const char* on_off : {"augment", "one-foray-batches"}) {
    if (parser.GetBool(on_off) && parser.GetBool(absl::StrCat("no-", on_off))) {
      return absl::InvalidArgumentError(
          absl::StrCat(program, ": --", on_off, " and --no-", on_off, ": give one or neither"));
    }
  }
  if (parser.GetBool("augment")) o->augment = train::ConditionAugmentOptions::Standard();
  if (parser.GetBool("no-augment")) o->augment = train::ConditionAugmentOptions{};
  if (parser.GetBool("one-foray-batches")) o->one_foray_per_batch = true;
  if (parser.GetBool("no-one-foray-batches")) o->one_foray_per_batch = false;
  if (!parser.Get("query-headings").empty()) {
    auto v = parser.GetInt("query-headings");
    if (!v.ok()) return v.status();
    o->query_headings = static_cast<int>(*v);
  }
  struct RealOpt { const char* name; double* out; };
  for (RealOpt opt : {RealOpt{"offset", &o->offset_m}, RealOpt{"query-lateral", &o->query_lateral_m},
                      RealOpt{"cross-drive-radius", &o->cross_drive_radius_m},
                      RealOpt{"cross-drive-share", &o->cross_drive_share},
                      RealOpt{"weight-average", &o->weight_average_decay},
                      RealOpt{"family-loss", &o->family_loss_weight}}) {
    if (parser.Get(opt.name).empty()) continue;
    auto v = parser.GetDouble(opt.name);
    if (!v.ok()) return v.status();
    *opt.out = *v;
  }
  o->family_loss_variances_only = parser.GetBool("family-loss-variances-only");
  // A radius asked for on the command line is meant: forays without poses are an error.
  if (!parser.Get("cross-drive-radius").empty()) o->cross_drive_optional = false;
  return absl::OkStatus();
}

std::string DescribeRecipe(train::TrainingRecipe recipe, const train::TrainOptions& o) {
  return absl::StrCat(
      train::TrainingRecipeName(recipe), " recipe: head ", o.head.empty() ? "of the preset" : o.head,
      ", offset ", o.offset_m, " m, cross-drive radius ", o.cross_drive_radius_m, " m",
      o.cross_drive_optional && o.cross_drive_radius_m > 0 ? " (where the forays have poses)" : "",
      o.augment.enabled() ? ", condition augmentation" : "",
      o.one_foray_per_batch ? ", one-foray batches" : "",
      o.weight_average_decay > 0 ? absl::StrCat(", weight average ", o.weight_average_decay) : "",
      o.family_loss_weight > 0
          ? absl::StrCat(", family loss ", o.family_loss_weight,
                         o.family_loss_variances_only ? " (variances only)" : "")
          : "");
}

}  // namespace radarplace::cli
