// INTERNAL (libtorch). Writing and reading a model folder's weights:
//   DIR/model.json   the manifest (model_manifest.h)
//   DIR/weights.pt   torch::pickle_save of a {name: tensor} dict with torchvision names;
//                    Python: `sd = torch.load("weights.pt")` gives the same dict.
// Thread-compatible: the functions touch only their arguments and the folder.
#pragma once

#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "lib/model/model_manifest.h"
#include "lib/model/networks.h"

namespace radarplace::model {

// All parameters and buffers of `net` (CPU, contiguous) as a name→tensor dict.
c10::Dict<std::string, torch::Tensor> StateDict(EmbeddingNetImpl& net);

// Writes the state dict to `path` atomically.
absl::Status SaveWeights(EmbeddingNetImpl& net, const std::string& path);
// Copies a saved state dict into `net`. Every parameter and buffer must be present
// with the same shape; errors name the file and the parameter.
absl::Status LoadWeights(EmbeddingNetImpl& net, const std::string& path);

// 64-bit FNV-1a over names, shapes and bytes of the state dict, as 16 hex digits.
std::string WeightsHash(EmbeddingNetImpl& net);

// Writes weights.pt and model.json (model_id = WeightsHash) into `dir` (created if
// missing). `manifest.info` geometry fields are taken from the network's config.
// Returns the manifest as written.
absl::StatusOr<ModelManifest> SaveModelFolder(const std::string& dir, EmbeddingNetImpl& net,
                                              ModelManifest manifest);

// Builds the network that a native manifest describes and loads its weights.
absl::StatusOr<EmbeddingNet> LoadNativeNetwork(const std::string& dir,
                                               const ModelManifest& manifest);

// NetworkConfig from a manifest's info.
NetworkConfig ConfigFromInfo(const ModelInfo& info);

}  // namespace radarplace::model
