#include "lib/train/validation.h"

#include <filesystem>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "lib/eval/run_method.h"
#include "lib/model/embedder.h"

namespace radarplace::train {
namespace {

bool SameFolder(const std::string& a, const std::string& b) {
  std::error_code ec;
  return std::filesystem::equivalent(a, b, ec) && !ec;
}

}  // namespace

ValidationScore PoolScores(const std::vector<ValidationScore>& scores) {
  ValidationScore pooled;
  double correct_all = 0, correct_rpt = 0, correct_rev = 0;
  for (const auto& s : scores) {
    correct_all += s.recall1_all * s.queries_all;
    correct_rpt += s.recall1_rpt * s.queries_rpt;
    correct_rev += s.recall1_rev * s.queries_rev;
    pooled.queries_all += s.queries_all;
    pooled.queries_rpt += s.queries_rpt;
    pooled.queries_rev += s.queries_rev;
  }
  auto ratio = [](double correct, int64_t n) { return n > 0 ? correct / n : 0.0; };
  pooled.recall1_all = ratio(correct_all, pooled.queries_all);
  pooled.recall1_rpt = ratio(correct_rpt, pooled.queries_rpt);
  pooled.recall1_rev = ratio(correct_rev, pooled.queries_rev);
  return pooled;
}

std::string DescribeScore(const ValidationScore& s) {
  auto part = [&](const char* name, double recall, int64_t queries, const char* none) {
    return NoQueriesIn(s, queries) ? std::string(none) : absl::StrFormat("%s %.4f", name, recall);
  };
  return absl::StrFormat("Recall@1 %.4f (%s, %s)", s.recall1_all,
                         part("rpt", s.recall1_rpt, s.queries_rpt, "no same-direction queries"),
                         part("rev", s.recall1_rev, s.queries_rev, "no reversed queries"));
}

absl::StatusOr<Validator> Validator::Open(const std::vector<std::string>& map_dirs,
                                          const std::vector<std::string>& query_dirs,
                                          const std::vector<std::string>& train_forays,
                                          bool maps_may_train) {
  if (map_dirs.empty() || map_dirs.size() != query_dirs.size()) {
    return absl::InvalidArgumentError(absl::StrCat(
        "validation: give both a map and a query foray for each pair, or neither; expected "
        "forays in pairs, got ", map_dirs.size(),
        " map and ", query_dirs.size(), " query forays"));
  }
  std::vector<Pair> pairs;
  for (size_t i = 0; i < map_dirs.size(); ++i) {
    std::vector<std::string> held_out = {query_dirs[i]};
    if (!maps_may_train) held_out.push_back(map_dirs[i]);
    for (const auto& dir : held_out) {
      for (const auto& train : train_forays) {
        if (SameFolder(dir, train)) {
          return absl::InvalidArgumentError(absl::StrCat(
              "validation: ", dir, " is also a training foray; validate on ",
              maps_may_train ? "a query drive the model does not train on"
                             : "a city the model does not train on"));
        }
      }
    }
    auto map = radar::Foray::Open(map_dirs[i]);
    if (!map.ok()) return map.status();
    auto query = radar::Foray::Open(query_dirs[i]);
    if (!query.ok()) return query.status();
    for (const auto* f : {&*map, &*query}) {
      if (auto s = eval::RequireGroundTruth(*f); !s.ok()) {
        return absl::InvalidArgumentError(absl::StrCat("validation: ", s.message()));
      }
    }
    pairs.push_back(Pair{*std::move(map), *std::move(query)});
  }
  return Validator(std::move(pairs));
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
  std::vector<ValidationScore> scores;
  for (const Pair& pair : pairs_) {
    auto results = eval::EvaluateModel(pair.map, pair.query, **embedder,
                                       {{place::Metric::kCosine, "val"}}, embed, options);
    if (!results.ok()) return results.status();
    const eval::Evaluation& e = results->front().evaluation;
    ValidationScore score;
    const auto read = [&](eval::Category c, double* recall, int64_t* queries) {
      const auto* r = e.RecallN(c);
      *recall = (r == nullptr || r->recall.empty()) ? 0.0 : r->recall[0];
      *queries = r == nullptr ? 0 : r->num_queries;
    };
    read(eval::Category::kAll, &score.recall1_all, &score.queries_all);
    read(eval::Category::kRpt, &score.recall1_rpt, &score.queries_rpt);
    read(eval::Category::kRev, &score.recall1_rev, &score.queries_rev);
    scores.push_back(score);
  }
  // One pair is returned as scored, not through the pooling's arithmetic.
  return scores.size() == 1 ? scores.front() : PoolScores(scores);
}

}  // namespace radarplace::train
