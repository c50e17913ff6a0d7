#include "lib/model/default_model.h"

#include <cstdlib>

namespace radarplace::model {

std::string DefaultModelDir() {
  if (const char* env = std::getenv("RADARPLACE_MODEL_DIR"); env != nullptr && *env != '\0') {
    return env;
  }
  return RADARPLACE_DEFAULT_MODEL_DIR;
}

}  // namespace radarplace::model
