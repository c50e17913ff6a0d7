// Where the shipped default model lives, for tools and servers run without a model flag.
// Torch-free.
#pragma once

#include <string>

namespace radarplace::model {

// The model folder to use when none is named: $RADARPLACE_MODEL_DIR when set (an image
// or package points it at its installed copy), else the repository's models/default
// this build was configured from. The folder is not checked here; LoadEmbedder reports
// what is wrong with it.
std::string DefaultModelDir();

}  // namespace radarplace::model
