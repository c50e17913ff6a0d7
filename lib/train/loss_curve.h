// The loss-curve figure of a training run (loss_curve.png): per-step loss in grey, its
// running mean in blue, epoch boundaries as vertical lines. Torch-free (OpenCV).
#pragma once

#include <string>
#include <vector>

#include "absl/status/status.h"

namespace radarplace::train {

// Draws `step_losses` (one per optimiser step) into a PNG at `path`.
// `steps_per_epoch` > 0 marks epoch boundaries. Errors: no losses, write failure.
absl::Status DrawLossCurve(const std::vector<double>& step_losses, int steps_per_epoch,
                           const std::string& title, const std::string& path);

}  // namespace radarplace::train
