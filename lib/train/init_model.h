// The model folder a training run starts from (`--init-from`), checked against the
// network the run trains. Torch-free.
#pragma once

#include <string>

#include "absl/status/statusor.h"
#include "lib/model/model_manifest.h"
#include "lib/model/network_config.h"

namespace radarplace::train {

// Reads DIR/model.json. Errors: no manifest, a runtime other than native, or a network
// field (backbone, head, width, dim, metres_per_pixel, dropout) that differs from `run`,
// named with both values.
absl::StatusOr<model::ModelManifest> ReadInitModel(const std::string& dir,
                                                   const model::NetworkConfig& run);

}  // namespace radarplace::train
