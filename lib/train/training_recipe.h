// The training recipes that `radarplace train` and `radarplace ablation` take the
// defaults of their options from.
//
//   shipped  the recipe of the shipped default model (models/default): vT batches, the
//            projection head, positives shifted up to ±3 m, positives from other drives
//            within 5 m (where the forays have ground truth), condition augmentation,
//            one foray per batch, and queries searched at 2 headings × 3 lateral views
//            (3.5 m), which validation uses and model.json records (1 heading for the
//            heading-invariant ring trunk). Why each part is
//            there, and what it buys, is in docs/training.md.
//   paper    the paper's recipe alone: vTR2 batches and none of the additions; queries
//            searched as driven only.
//
// The `paper` preset (VGG-19, W = 256, 0.5 m/px) defaults to the paper's recipe, so that
// preset stays the paper's method; the others default to the shipped one. An option a
// caller sets after ApplyTrainingRecipe overrides the recipe's value.
#pragma once

#include <string>
#include <string_view>

#include "absl/status/statusor.h"
#include "lib/train/trainer.h"

namespace radarplace::train {

enum class TrainingRecipe { kShipped, kPaper };

// "shipped" or "paper".
const char* TrainingRecipeName(TrainingRecipe recipe);
// Accepts the names above; the error names the bad value.
absl::StatusOr<TrainingRecipe> ParseTrainingRecipe(std::string_view name);
// The recipe a network preset implies when none is named.
TrainingRecipe DefaultTrainingRecipe(const std::string& preset);

// Sets every field of `o` that the recipe decides: strategy, head, offset_m,
// one_foray_per_batch, cross_drive_radius_m / share / optional, augment,
// query_headings and query_lateral_m. Other fields are left as they are; set `preset`
// and `backbone` first (the query headings depend on the trunk).
void ApplyTrainingRecipe(TrainingRecipe recipe, TrainOptions* o);

}  // namespace radarplace::train
