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

// 64-bit FNV-1a over names, shapes and bytes of the state dict, as 16 hex digits. It
// seeds a native model's dropout masks (embedder.cc), so it names the weights alone.
std::string WeightsHash(EmbeddingNetImpl& net);

// A native model's id (ModelInfo::model_id): the weights' hash continued over everything
// else that decides what a scan embeds to: backbone, head, W, metres per pixel, d and the
// dropout p. One set of weights read at another pixel size, or with another head or p,
// embeds scans differently, so it is another model to every route.
std::string NativeModelId(EmbeddingNetImpl& net);

// Writes weights.pt and model.json (model_id = NativeModelId) into `dir` (created if
// missing). `manifest.info` geometry fields are taken from the network's config.
// Returns the manifest as written.
absl::StatusOr<ModelManifest> SaveModelFolder(const std::string& dir, EmbeddingNetImpl& net,
                                              ModelManifest manifest);

// Builds the network that a native manifest describes and loads its weights. The
// manifest's model_id must be the loaded network's NativeModelId: a folder whose weights
// file or network fields changed after it was written is refused, both ids named.
// `weights_hash`, when given, receives the loaded weights' WeightsHash.
absl::StatusOr<EmbeddingNet> LoadNativeNetwork(const std::string& dir,
                                               const ModelManifest& manifest,
                                               std::string* weights_hash = nullptr);

// NetworkConfig from a manifest's info.
NetworkConfig ConfigFromInfo(const ModelInfo& info);

}  // namespace radarplace::model
