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

void ApplyTrainingRecipe(TrainingRecipe recipe, TrainOptions* o) {
  if (recipe == TrainingRecipe::kPaper) {
    o->strategy = "vTR2";
    o->head.clear();  // the preset's: classifier for lite and paper
    o->offset_m = 0;
    o->one_foray_per_batch = false;
    o->cross_drive_radius_m = 0;
    o->cross_drive_share = 0.5;
    o->cross_drive_optional = false;
    o->augment = ConditionAugmentOptions{};
    o->query_headings = 1;
    o->query_lateral_m = 0;
    return;
  }
  o->strategy = "vT";
  o->head = "projection";
  o->offset_m = 3.0;
  o->one_foray_per_batch = true;
  o->cross_drive_radius_m = 5.0;
  o->cross_drive_share = 0.5;
  // A user's own forays may have no ground truth; training then goes on with the
  // temporal positives alone instead of failing.
  o->cross_drive_optional = true;
  o->augment = ConditionAugmentOptions::Standard();
  // The ring trunk pools over azimuth, so a query turned 180° embeds as it was driven:
  // a second heading would cost an embedding and find nothing new.
  o->query_headings = (o->preset == "ring" || o->backbone == "ring") ? 1 : 2;
  o->query_lateral_m = 3.5;
}

}  // namespace radarplace::train
