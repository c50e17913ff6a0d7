#include "lib/train/training_recipe.h"

#include "absl/strings/str_cat.h"

namespace radarplace::train {

const char* TrainingRecipeName(TrainingRecipe recipe) {
  return recipe == TrainingRecipe::kPaper ? "paper" : "shipped";
}

absl::StatusOr<TrainingRecipe> ParseTrainingRecipe(std::string_view name) {
  if (name == "shipped") return TrainingRecipe::kShipped;
  if (name == "paper") return TrainingRecipe::kPaper;
  return absl::InvalidArgumentError(
      absl::StrCat("defaults: expected shipped or paper, got '", std::string(name), "'"));
}

TrainingRecipe DefaultTrainingRecipe(const std::string& preset) {
  return preset == "paper" ? TrainingRecipe::kPaper : TrainingRecipe::kShipped;
}

namespace {

// The fields a recipe decides, from one set of options to another.
void CopyRecipeFields(const TrainOptions& from, TrainOptions* to) {
  to->strategy = from.strategy;
  to->head = from.head;
  to->offset_m = from.offset_m;
  to->one_foray_per_batch = from.one_foray_per_batch;
  to->cross_drive_radius_m = from.cross_drive_radius_m;
  to->cross_drive_share = from.cross_drive_share;
  to->cross_drive_optional = from.cross_drive_optional;
  to->augment = from.augment;
  to->query_headings = from.query_headings;
  to->query_lateral_m = from.query_lateral_m;
}

}  // namespace

void ApplyTrainingRecipe(TrainingRecipe recipe, TrainOptions* o) {
  // TrainOptions' own defaults are the paper's recipe (vTR2, the preset's head, none of
  // the additions, queries as driven).
  TrainOptions r;
  if (recipe == TrainingRecipe::kShipped) {
    r.strategy = "vT";
    r.head = "projection";
    r.offset_m = 3.0;
    r.one_foray_per_batch = true;
    r.cross_drive_radius_m = 5.0;
    // A user's own forays may have no ground truth; training then goes on with the
    // temporal positives alone instead of failing.
    r.cross_drive_optional = true;
    r.augment = ConditionAugmentOptions::Standard();
    // The ring trunk pools over azimuth, so a query turned 180° embeds as it was driven:
    // a second heading would cost an embedding and find nothing new.
    r.query_headings = (o->preset == "ring" || o->backbone == "ring") ? 1 : 2;
    r.query_lateral_m = 3.5;
  }
  CopyRecipeFields(r, o);
}

}  // namespace radarplace::train
