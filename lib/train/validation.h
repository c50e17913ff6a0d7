// Held-out validation during training: Recall@1 of a query foray against a map foray of
// a city the model does not train on, scored by the same pipeline as `radarplace eval`
// (deterministic embeddings, cosine distance, 25 m boundary, rpt/rev decomposition), so
// a logged value is exactly what `radarplace eval --method cosine` reports for that
// checkpoint. Several pairs (cities) are pooled: each category's Recall@1 is its correct
// queries over its queries, summed over the pairs, so one city's luck moves the kept
// step less. Torch-free.
//
// Thread-compatible: one Score() at a time per Validator.
#pragma once

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "lib/radar/foray.h"

namespace radarplace::train {

struct ValidationScore {
  double recall1_all = 0;  // Recall@1 at 25 m, every query with a true map scan
  double recall1_rpt = 0;  // same-heading revisits only
  double recall1_rev = 0;  // other-heading revisits only (0 when the pair has none)
  // Queries counted per category, summed over the pairs (pooling weights).
  int64_t queries_all = 0, queries_rpt = 0, queries_rev = 0;
};

// Pools scores of disjoint query sets: each category's recall weighted by its queries.
ValidationScore PoolScores(const std::vector<ValidationScore>& scores);

// Whether a category of `s` had no query (its recall means nothing): known only when the
// counts are (queries_all > 0; records older than the counts have none).
inline bool NoQueriesIn(const ValidationScore& s, int64_t category_queries) {
  return s.queries_all > 0 && category_queries == 0;
}

// "Recall@1 0.9202 (rpt 0.9202, rev 0.7706)"; a category the pair has no query of reads
// "no reversed queries" (or same-direction) instead of a recall of 0. A score whose
// counts are unknown (queries_all 0, as read from a record older than the counts) prints
// every recall.
std::string DescribeScore(const ValidationScore& s);

class Validator {
 public:
  // Opens the pairs map_dirs[i] / query_dirs[i] and checks their ground truth. Errors
  // name the foray; counts that differ or are zero are refused, and so is a foray that
  // is also among `train_forays` (same folder): it would not be held out. With
  // `maps_may_train`, only the queries must be held out (a new drive against a taught
  // one of the same route, held_out_validation.h).
  static absl::StatusOr<Validator> Open(const std::vector<std::string>& map_dirs,
                                        const std::vector<std::string>& query_dirs,
                                        const std::vector<std::string>& train_forays,
                                        bool maps_may_train = false);
  // One pair.
  static absl::StatusOr<Validator> Open(const std::string& map_dir, const std::string& query_dir,
                                        const std::vector<std::string>& train_forays) {
    return Open(std::vector<std::string>{map_dir}, std::vector<std::string>{query_dir},
                train_forays);
  }

  size_t pairs() const { return pairs_.size(); }
  // Scores the model folder `model_dir` (LoadEmbedder) on every pair, pooled.
  absl::StatusOr<ValidationScore> Score(const std::string& model_dir, int threads) const;

 private:
  struct Pair {
    radar::Foray map;
    radar::Foray query;
  };
  explicit Validator(std::vector<Pair> pairs) : pairs_(std::move(pairs)) {}
  std::vector<Pair> pairs_;
};

}  // namespace radarplace::train
