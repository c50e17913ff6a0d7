// What architecture to build: backbone, input geometry, embedding size, dropout.
// Torch-free so that option parsing and model.json handling compile without libtorch.
#pragma once

#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace radarplace::model {

struct NetworkConfig {
  std::string backbone = "lite";   // "vgg19", "resnet152" or "lite"
  int width = 128;                 // W: input is 1×W×W
  double metres_per_pixel = 1.0;
  int dim = 256;                   // d: fc6 and fc7 both have d outputs
  double dropout = 0.5;            // p of the head's two dropout layers

  // backbone known, W ≥ 32 (five 2× poolings), d ≥ 1, 0 ≤ p < 1, resolution > 0.
  absl::Status Validate() const;
};

// "lite": narrow VGG-style, W=128, 1.0 m/px, d=256, dropout 0.1 (CPU training in
// minutes; with p=0.5 at d=256 the loss stayed flat over the first 60-150 steps).
// "paper": VGG-19, W=256, 0.5 m/px, d=4096, dropout 0.5 (the paper's configuration).
absl::StatusOr<NetworkConfig> PresetConfig(const std::string& preset);

}  // namespace radarplace::model
