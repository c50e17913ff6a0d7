// model.json: the sidecar that describes a model folder (docs/model-format.md).
// Torch-free: tools can read what a model is without loading it.
#pragma once

#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "lib/model/embedder.h"

namespace radarplace::model {

inline constexpr char kManifestFile[] = "model.json";
inline constexpr char kWeightsFile[] = "weights.pt";
inline constexpr int kManifestVersion = 1;

struct ModelManifest {
  ModelInfo info;
  // "native": weights.pt (a pickled name→tensor dict) loaded into the C++ network that
  // info.backbone names. "torchscript": a scripted module exposing trunk() and head().
  std::string runtime = "native";
  std::string weights_file = kWeightsFile;   // native runtime, relative to the folder
  std::string torchscript_file;              // torchscript runtime, relative to the folder
  // "composite": the sub-folders, in order, holding the member models whose families
  // are joined (lib/model/composite_embedder.h). Plain names: no '/' and not "." or "..".
  std::vector<std::string> members;
  // Free-form JSON object describing the training run (forays, epochs, seed, loss).
  std::string training_json = "{}";
};

// Writes DIR/model.json (atomically: temporary file, then rename).
absl::Status WriteManifest(const std::string& dir, const ModelManifest& manifest);
// Reads DIR/model.json; errors name the file and the missing or ill-typed field.
absl::StatusOr<ModelManifest> ReadManifest(const std::string& dir);

}  // namespace radarplace::model
