#include "cli/experiment_inputs.h"

#include "lib/eval/recipe.h"

namespace radarplace::cli {

bool ReadExperimentInputs(const ArgParser& parser, bool with_train, ExperimentInputs* inputs,
                          std::string* usage_error, absl::Status* error) {
  ExperimentInputs in;
  if (with_train) in.train_dirs = parser.GetList("train");
  in.map_dir = parser.Get("map");
  in.query_dir = parser.Get("query");
  if (parser.Has("recipe")) {
    auto recipe = eval::ReadRecipe(parser.Get("recipe"));
    if (!recipe.ok()) {
      *error = recipe.status();
      return false;
    }
    if (!parser.Has("data-root")) {
      *usage_error = "--recipe needs --data-root";
      return false;
    }
    auto resolved = eval::ResolveRecipe(*recipe, parser.Get("data-root"),
                                        with_train && in.train_dirs.empty());
    if (!resolved.ok()) {
      *error = resolved.status();
      return false;
    }
    in.options = recipe->eval;
    in.sc_candidates = recipe->sc_candidates;
    in.recipe_name = recipe->name;
    if (in.map_dir.empty()) in.map_dir = resolved->map_dir;
    if (in.query_dir.empty()) in.query_dir = resolved->query_dir;
    if (with_train && in.train_dirs.empty()) in.train_dirs = resolved->train_dirs;
  }
  if (in.map_dir.empty() || in.query_dir.empty() || (with_train && in.train_dirs.empty())) {
    *usage_error = with_train
                       ? "--train, --map and --query (or --recipe with --data-root) are required"
                       : "--map and --query (or --recipe) are required";
    return false;
  }
  if (parser.Has("sc-candidates")) {
    auto v = parser.GetInt("sc-candidates");
    if (!v.ok() || *v < 0) {
      *usage_error = "--sc-candidates: expected an integer ≥ 0";
      return false;
    }
    in.sc_candidates = static_cast<int>(*v);
  }
  *inputs = std::move(in);
  return true;
}

}  // namespace radarplace::cli
