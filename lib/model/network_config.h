// What architecture to build: backbone, input geometry, embedding size, dropout.
// Torch-free so that option parsing and model.json handling compile without libtorch.
#pragma once

#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace radarplace::model {

struct NetworkConfig {
  std::string backbone = "lite";   // "vgg19", "resnet152", "lite" or "ring"
  int width = 128;                 // W: input is 1×W×W
  double metres_per_pixel = 1.0;
  int dim = 256;                   // d: fc6 and fc7 both have d outputs
  double dropout = 0.5;            // p of the head's dropout layers
  // "classifier": fc6 → ReLU → Dropout → fc7 → ReLU → Dropout (torchvision's VGG
  // classifier, the paper's head). "projection": fc6 → ReLU → Dropout → fc7, so every
  // output dimension mixes dropped units and an MC-dropout family has variance in every
  // dimension (the classifier's final ReLU → Dropout makes most variances exactly 0).
  std::string head = "classifier";

  // backbone and head known, W ≥ 32 (five 2× poolings; "ring": a multiple of 32),
  // d ≥ 1, 0 ≤ p < 1, resolution > 0.
  absl::Status Validate() const;
};

// Whether a head's MC-dropout families have a closed form (EmbeddingNetImpl::
// ClosedFormVariance): the projection head's one dropout feeds its last linear layer, so a
// family's spread is a linear map of the mask's; the classifier's ReLU → Dropout after fc7
// has none. The one test every caller (network, manifest, composite, embedder, trainer) uses.
inline bool HeadHasClosedFormFamilies(const std::string& head) { return head == "projection"; }

// "ring" (the default for fleets): the lite trunk's widths on a polar resampling of the
// W=128, 1.0 m/px image, azimuth-circular convolutions and pooling over azimuth, so the
// embedding is invariant to the vehicle's heading by construction; d=256, projection
// head, dropout 0.2.
// "lite": narrow VGG-style, W=128, 1.0 m/px, d=256, dropout 0.1 (CPU training in
// minutes; with p=0.5 at d=256 the loss stayed flat over the first 60-150 steps).
// "paper": VGG-19, W=256, 0.5 m/px, d=4096, dropout 0.5 (the paper's configuration).
absl::StatusOr<NetworkConfig> PresetConfig(const std::string& preset);

}  // namespace radarplace::model
