// How `radarplace ablation` makes one strategy's model. With one pixel size (the
// default) it is one network. With several it is one network per pixel size, each
// trained under the same options, joined into one composite model
// (lib/model/composite_embedder.h), which is how the shipped model is built, so that
// the strategies can be compared under the shipped model's whole recipe. A network
// may be trained without the lateral search its queries are served with (validation is
// then 3× cheaper, as the shipped networks were trained); the served search is written
// into the model that is evaluated.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "lib/train/trainer.h"

namespace radarplace::cli {

struct StrategyModelOptions {
  // Metres per pixel of the strategy's networks, in member order; empty: the preset's
  // (one network). Two or more make a composite.
  std::vector<double> resolutions;
  // The lateral search (metres) the evaluated model's model.json gets; unset: the one
  // it was trained with.
  std::optional<double> served_lateral_m;
  // Keep a model (or a composite's member) whose model.json already exists.
  bool reuse = false;
};

// The folder of the network of `strategy_dir` (OUT/models/<strategy>) at `resolution`
// in a composite: "<strategy_dir>-<resolution>m", e.g. models/vT-2m.
std::string MemberFolder(const std::string& strategy_dir, double resolution);

// Checks `options` before any training: each pixel size positive, none twice, and
// together a composite that can be built from networks of `preset` (whole multiples of
// the finest pixel size, centred fields, not too wide); a served lateral search that
// the finest field can render (loading each model checks it again, on its own field).
// Errors name the option and the value at fault.
absl::Status CheckStrategyModelOptions(const StrategyModelOptions& options,
                                       const std::string& preset);

// Trains (or reuses) the model of `o.strategy` into `o.out_dir` as `options` says and
// appends one report line per network trained or reused, and one for the composite, to
// `lines`. Returns the folder to evaluate (o.out_dir).
absl::StatusOr<std::string> MakeStrategyModel(const train::TrainOptions& o,
                                              const StrategyModelOptions& options,
                                              std::vector<std::string>* lines);

}  // namespace radarplace::cli
