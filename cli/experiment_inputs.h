// What `radarplace eval` and `radarplace ablation` both read from their flags: the forays
// (directly or from a recipe under a data root) and the evaluation settings a recipe
// carries. Flags given on the command line win over the recipe.
#pragma once

#include <string>
#include <vector>

#include "lib/common/arg_parser.h"
#include "lib/eval/metrics.h"

namespace radarplace::cli {

struct ExperimentInputs {
  std::vector<std::string> train_dirs;  // only when asked for (ablation)
  std::string map_dir;
  std::string query_dir;
  std::string recipe_name;              // empty without --recipe
  eval::EvalOptions options;            // the recipe's, else the defaults
  int sc_candidates = 25;               // Scan Context ring-key candidates (0 = all)
};

// Reads --recipe, --data-root, --map, --query, --sc-candidates and, with `with_train`,
// --train. On failure returns false with `*usage_error` set for a wrong or missing flag
// (the caller shows its usage) or `*error` set for a recipe that cannot be read or
// resolved (the caller reports it).
bool ReadExperimentInputs(const ArgParser& parser, bool with_train, ExperimentInputs* inputs,
                          std::string* usage_error, absl::Status* error);

}  // namespace radarplace::cli
