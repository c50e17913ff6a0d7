#include "lib/model/network_config.h"

#include "absl/strings/str_cat.h"

namespace radarplace::model {

absl::Status NetworkConfig::Validate() const {
  if (backbone != "vgg19" && backbone != "resnet152" && backbone != "lite") {
    return absl::InvalidArgumentError(absl::StrCat(
        "backbone: expected vgg19, resnet152 or lite, got '", backbone, "'"));
  }
  if (width < 32) {
    return absl::InvalidArgumentError(
        absl::StrCat("width: expected at least 32 pixels (five 2x poolings), got ", width));
  }
  if (!(metres_per_pixel > 0)) {
    return absl::InvalidArgumentError(
        absl::StrCat("metres_per_pixel: expected > 0, got ", metres_per_pixel));
  }
  if (dim < 1) return absl::InvalidArgumentError(absl::StrCat("dim: expected >= 1, got ", dim));
  if (!(dropout >= 0 && dropout < 1)) {
    return absl::InvalidArgumentError(
        absl::StrCat("dropout: expected 0 <= p < 1, got ", dropout));
  }
  return absl::OkStatus();
}

absl::StatusOr<NetworkConfig> PresetConfig(const std::string& preset) {
  NetworkConfig config;
  if (preset == "lite") {
    config.backbone = "lite";
    config.width = 128;
    config.metres_per_pixel = 1.0;
    config.dim = 256;
    config.dropout = 0.1;
  } else if (preset == "paper") {
    config.backbone = "vgg19";
    config.width = 256;
    config.metres_per_pixel = 0.5;
    config.dim = 4096;
    config.dropout = 0.5;
  } else {
    return absl::InvalidArgumentError(
        absl::StrCat("preset: expected lite or paper, got '", preset, "'"));
  }
  return config;
}

}  // namespace radarplace::model
