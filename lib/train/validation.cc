#include "lib/train/validation.h"

#include <filesystem>

#include "absl/strings/str_cat.h"
#include "lib/eval/run_method.h"
#include "lib/model/embedder.h"

namespace radarplace::train {
namespace {

bool SameFolder(const std::string& a, const std::string& b) {
  std::error_code ec;
  return std::filesystem::equivalent(a, b, ec) && !ec;
}

}  // namespace

absl::StatusOr<Validator> Validator::Open(const std::string& map_dir, const std::string& query_dir,
                                          const std::vector<std::string>& train_forays) {
  for (const auto& dir : {map_dir, query_dir}) {
    for (const auto& train : train_forays) {
      if (SameFolder(dir, train)) {
        return absl::InvalidArgumentError(absl::StrCat(
            "validation: ", dir, " is also a training foray; validate on a city the model does "
            "not train on"));
      }
    }
  }
  auto map = radar::Foray::Open(map_dir);
  if (!map.ok()) return map.status();
  auto query = radar::Foray::Open(query_dir);
  if (!query.ok()) return query.status();
  for (const auto* f : {&*map, &*query}) {
    if (auto s = eval::RequireGroundTruth(*f); !s.ok()) {
      return absl::InvalidArgumentError(absl::StrCat("validation: ", s.message()));
    }
  }
  return Validator(*std::move(map), *std::move(query));
}

absl::StatusOr<ValidationScore> Validator::Score(const std::string& model_dir, int threads) const {
  model::RuntimeOptions runtime;
  runtime.threads = threads;
  auto embedder = model::LoadEmbedder(model_dir, runtime);
  if (!embedder.ok()) return embedder.status();
  eval::EmbedForayOptions embed;
  embed.deterministic_only = true;
  embed.show_progress = false;
  embed.search = eval::ServedQuerySearch((*embedder)->info());
  embed.threads = 1;  // decoding overlaps the network; the trainer's loaders are idle now
  eval::EvalOptions options;
  options.max_n = 1;
  auto results = eval::EvaluateModel(map_, query_, **embedder, {{place::Metric::kCosine, "val"}},
                                     embed, options);
  if (!results.ok()) return results.status();
  const eval::Evaluation& e = results->front().evaluation;
  ValidationScore score;
  const auto recall1 = [&](eval::Category c) {
    const auto* r = e.RecallN(c);
    return (r == nullptr || r->recall.empty()) ? 0.0 : r->recall[0];
  };
  score.recall1_all = recall1(eval::Category::kAll);
  score.recall1_rpt = recall1(eval::Category::kRpt);
  score.recall1_rev = recall1(eval::Category::kRev);
  return score;
}

}  // namespace radarplace::train
