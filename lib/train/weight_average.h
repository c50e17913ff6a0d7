// INTERNAL to the trainer: an exponential moving average of a network's weights
// (Polyak averaging), the weights a run validates and keeps when asked to.
//
// A contrastive run on a few cities' forays moves a lot from step to step: the held-out
// Recall@1 of consecutive validations of the shipped recipe differs by up to 4 points,
// so keeping the best of ten validations keeps partly the luck of one step. The average
// of the recent weights is a smoother model than any one of them.
//
// After update t (t = 1, 2, ...), with the decay warmed up as min(decay, (1 + t)/(10 + t))
// so that the first averages follow the weights closely instead of the initialisation:
//   average ← d_t · average + (1 − d_t) · weights.
// Includes libtorch.
#pragma once

#include <string>
#include <vector>

#include <torch/torch.h>

#include "absl/status/status.h"
#include "lib/model/networks.h"

namespace radarplace::train {

class WeightAverage {
 public:
  // Starts the average at `net`'s current parameters. `decay` in (0, 1).
  WeightAverage(model::EmbeddingNetImpl& net, double decay);

  // Folds the network's current parameters into the average (one optimiser step).
  void Update(model::EmbeddingNetImpl& net);

  // Exchanges the network's parameters with the average. Twice is the identity, so
  //   Swap(net); score or save net; Swap(net);
  // scores the average and leaves training where it was.
  void Swap(model::EmbeddingNetImpl& net);

  int64_t updates() const { return updates_; }
  // The decay the next Update uses.
  double DecayOfNextUpdate() const;

  // OUT/checkpoint/weight_average.pt: the averaged tensors and the update count, so a
  // resumed run averages on exactly as an uninterrupted one.
  absl::Status Save(const std::string& path) const;
  // INVALID_ARGUMENT for a file that does not hold this network's shapes.
  absl::Status Load(const std::string& path);

 private:
  double decay_;
  int64_t updates_ = 0;
  std::vector<torch::Tensor> average_;  // parallel to net.parameters()
};

}  // namespace radarplace::train
