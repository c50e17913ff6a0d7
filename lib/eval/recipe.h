// Experiment recipes: the paper's dataset splits and evaluation settings in a small text
// file, so that one command reruns an experiment on a user's copy of the data.
//
// Format: one `key = value` per line; `#` starts a comment; values are space-separated
// lists where a list is expected. Keys:
//   name                    free text
//   dataset                 oxford | mulran (informational; forays are auto-detected)
//   map, query              foray folder names under the data root
//   train                   glob patterns (fnmatch) of training foray folders under the
//                           data root; map and query never match. `*` = all the others.
//   boundaries_m            PR boundaries, e.g. `25 50`
//   recall_at_n_boundary_m  e.g. `25`
//   rpt_max_heading_deg     rpt/rev split, e.g. `90`
//   sc_candidates           Scan Context ring-key candidates (0 = all)
// Unknown keys and malformed numbers are errors naming the file and line.
#pragma once

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "lib/eval/metrics.h"

namespace radarplace::eval {

struct Recipe {
  std::string path;
  std::string name;
  std::string dataset;
  std::string map;
  std::string query;
  std::vector<std::string> train_patterns;
  EvalOptions eval;
  int sc_candidates = 25;
};

absl::StatusOr<Recipe> ParseRecipe(const std::string& text, const std::string& path);
absl::StatusOr<Recipe> ReadRecipe(const std::string& path);

struct ResolvedRecipe {
  std::string map_dir;
  std::string query_dir;
  std::vector<std::string> train_dirs;  // sorted by name
};

// Joins the recipe's names to `data_root`. Errors: map or query folder missing, or (when
// `need_train`) no training folder matching the patterns.
absl::StatusOr<ResolvedRecipe> ResolveRecipe(const Recipe& recipe, const std::string& data_root,
                                             bool need_train);

}  // namespace radarplace::eval
