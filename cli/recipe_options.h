// The options `radarplace train` and `radarplace ablation` share that choose a training
// recipe (lib/train/training_recipe.h): --defaults, and the options whose defaults come
// from the recipe (strategy, head, offset, cross-drive positives, augmentation, one-foray
// batches, query search). Any of them given on the command line overrides the recipe.
#pragma once

#include <string>

#include "absl/status/status.h"
#include "lib/common/arg_parser.h"
#include "lib/train/trainer.h"
#include "lib/train/training_recipe.h"

namespace radarplace::cli {

// Declares the options; `with_strategy` adds --strategy (ablation trains every strategy).
void AddRecipeOptions(ArgParser& parser, bool with_strategy);

// Applies the recipe (--defaults, or the one `o->preset` implies) to `o`, then every
// recipe option given. `o->preset` must be set. An error is a usage error that starts
// with `program` and names the option and the bad value.
absl::Status ReadRecipeOptions(const ArgParser& parser, const std::string& program,
                               bool with_strategy, train::TrainOptions* o,
                               train::TrainingRecipe* recipe);

// "shipped recipe: head projection, offset 3 m, ..." for reports.
std::string DescribeRecipe(train::TrainingRecipe recipe, const train::TrainOptions& o);

}  // namespace radarplace::cli
