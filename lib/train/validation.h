// Held-out validation during training: Recall@1 of a query foray against a map foray of
// a city the model does not train on, scored by the same pipeline as `radarplace eval`
// (deterministic embeddings, cosine distance, 25 m boundary, rpt/rev decomposition), so
// a logged value is exactly what `radarplace eval --method cosine` reports for that
// checkpoint. Torch-free.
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
};

class Validator {
 public:
  // Opens both forays and checks their ground truth. Errors name the foray; a pair that
  // is also among `train_forays` (same folder) is refused: it would not be held out.
  static absl::StatusOr<Validator> Open(const std::string& map_dir, const std::string& query_dir,
                                        const std::vector<std::string>& train_forays);

  // Scores the model folder `model_dir` (LoadEmbedder) on the pair.
  absl::StatusOr<ValidationScore> Score(const std::string& model_dir, int threads) const;

 private:
  Validator(radar::Foray map, radar::Foray query)
      : map_(std::move(map)), query_(std::move(query)) {}
  radar::Foray map_;
  radar::Foray query_;
};

}  // namespace radarplace::train
