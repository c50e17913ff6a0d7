// A training run stopped after its first epoch and resumed from its checkpoint: what
// the resume tests compare with the same run uninterrupted.
#pragma once

#include "absl/status/statusor.h"
#include "lib/train/trainer.h"

namespace radarplace::train::testing_util {

// Trains `options` for one epoch into options.out_dir, then resumes it to
// options.epochs; returns the resumed call's result.
inline absl::StatusOr<TrainResult> TrainInterruptedAfterFirstEpoch(TrainOptions options) {
  TrainOptions first = options;
  first.epochs = 1;
  first.resume = false;
  if (auto started = Train(first); !started.ok()) return started.status();
  options.resume = true;
  return Train(options);
}

}  // namespace radarplace::train::testing_util
