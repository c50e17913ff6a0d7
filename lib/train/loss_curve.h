// The loss-curve figure of a training run (loss_curve.png): per-step loss in grey, its
// running mean in blue, epoch boundaries as vertical lines, and, when the run was
// validated, held-out Recall@1 in green on a 0-1 scale at the right. Torch-free (OpenCV).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"

namespace radarplace::train {

// Draws `step_losses` (one per optimiser step) into a PNG at `path`.
// `steps_per_epoch` > 0 marks epoch boundaries; `validation` holds (step index, Recall@1
// in [0, 1]) points; `initial_recall`, the initial weights' Recall@1, is drawn as a
// dashed level across the plot (the baseline the trained steps must beat). Errors: no
// losses, write failure.
absl::Status DrawLossCurve(const std::vector<double>& step_losses, int steps_per_epoch,
                           const std::string& title, const std::string& path,
                           const std::vector<std::pair<int64_t, double>>& validation = {},
                           std::optional<double> initial_recall = std::nullopt);

}  // namespace radarplace::train
