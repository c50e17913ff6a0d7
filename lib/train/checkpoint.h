// INTERNAL to the trainer: a training run's checkpoint folder (OUT/checkpoint): the
// weights, Adam's state, the log rows and the config it was made with, so that a resumed
// run continues exactly where an interrupted one stopped. Includes libtorch.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <torch/torch.h>

#include "absl/status/status.h"
#include "lib/model/networks.h"
#include "lib/train/training_log.h"
#include "lib/train/validation.h"
#include "lib/train/weight_average.h"

namespace radarplace::train {

// The checkpoint keeps its own copy of best_weights.pt, so that after a resume the best
// weights always belong to a validation the checkpoint's rows record.
class Checkpoint {
 public:
  explicit Checkpoint(const std::string& out_dir)
      : dir_(out_dir + "/checkpoint"), best_(out_dir + "/best_weights.pt") {}
  bool exists() const;

  // state.json is written last, so a checkpoint without it is incomplete. `initial` is
  // the initial weights' validation score of a validated run, kept so that a resumed
  // run still records and draws it. `average` (optional) is the run's weight average,
  // which Load then needs too (the config records whether a run averages).
  absl::Status Save(model::EmbeddingNetImpl& net, torch::optim::Adam& optimizer,
                    const nlohmann::json& config, int epochs_done,
                    const std::vector<double>& epoch_losses, const std::vector<StepRow>& rows,
                    const std::optional<ValidationScore>& initial,
                    const WeightAverage* average = nullptr);
  // FAILED_PRECONDITION when the checkpoint was made with another config. `initial` is
  // left empty for a checkpoint that has none (an unvalidated run, or an older format).
  absl::Status Load(model::EmbeddingNetImpl& net, torch::optim::Adam& optimizer,
                    const nlohmann::json& config, int* epochs_done,
                    std::vector<double>* epoch_losses, std::vector<StepRow>* rows,
                    std::optional<ValidationScore>* initial,
                    WeightAverage* average = nullptr);

 private:
  std::string dir_;
  std::string best_;
};

}  // namespace radarplace::train
