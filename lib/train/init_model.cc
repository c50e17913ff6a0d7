#include "lib/train/init_model.h"

#include <cmath>

#include "absl/strings/str_cat.h"

namespace radarplace::train {

absl::StatusOr<model::ModelManifest> ReadInitModel(const std::string& dir,
                                                   const model::NetworkConfig& run) {
  auto manifest = model::ReadManifest(dir);
  if (!manifest.ok()) return manifest.status();
  const std::string where = absl::StrCat("init-from ", dir, ": ");
  if (manifest->runtime == "composite") {
    return absl::InvalidArgumentError(absl::StrCat(
        where, "a composite model has no single network to continue; name one of its members (",
        dir, "/", manifest->members.front(), " ...)"));
  }
  if (manifest->runtime != "native") {
    return absl::InvalidArgumentError(absl::StrCat(
        where, "expected a native model (weights.pt), got runtime '", manifest->runtime, "'"));
  }
  const model::ModelInfo& has = manifest->info;
  auto differs = [&](const char* field, const std::string& got, const std::string& want) {
    return absl::InvalidArgumentError(absl::StrCat(where, field, " is ", got,
                                                   ", this run trains ", want));
  };
  if (has.backbone != run.backbone) return differs("backbone", has.backbone, run.backbone);
  if (has.head != run.head) return differs("head", has.head, run.head);
  if (has.width != run.width) return differs("width", absl::StrCat(has.width), absl::StrCat(run.width));
  if (has.dim != run.dim) return differs("dim", absl::StrCat(has.dim), absl::StrCat(run.dim));
  if (std::abs(has.metres_per_pixel - run.metres_per_pixel) > 1e-9) {
    return differs("metres_per_pixel", absl::StrCat(has.metres_per_pixel),
                   absl::StrCat(run.metres_per_pixel));
  }
  if (std::abs(has.dropout - run.dropout) > 1e-9) {
    return differs("dropout", absl::StrCat(has.dropout), absl::StrCat(run.dropout));
  }
  return manifest;
}

}  // namespace radarplace::train
