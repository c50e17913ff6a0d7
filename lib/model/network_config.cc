#include "lib/model/network_config.h"

#include "absl/strings/str_cat.h"

namespace radarplace::model {

absl::Status NetworkConfig::Validate() const {
  if (backbone != "vgg19" && backbone != "resnet152" && backbone != "lite" &&
      backbone != "ring") {
    return absl::InvalidArgumentError(absl::StrCat(
        "backbone: expected vgg19, resnet152, lite or ring, got '", backbone, "'"));
  }
  if (head != "classifier" && head != "projection") {
    return absl::InvalidArgumentError(
        absl::StrCat("head: expected classifier or projection, got '", head, "'"));
  }
  if (width < 32) {
    return absl::InvalidArgumentError(
        absl::StrCat("width: expected at least 32 pixels (five 2x poolings), got ", width));
  }
  if (backbone == "ring" && width % 32 != 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        "width: the ring backbone needs a multiple of 32 (W azimuths, W/2 rings), got ", width));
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
  if (preset == "ring") {
    config.backbone = "ring";
    config.width = 128;
    config.metres_per_pixel = 1.0;
    config.dim = 256;
    config.dropout = 0.2;
    config.head = "projection";
  } else if (preset == "lite") {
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
        absl::StrCat("preset: expected ring, lite or paper, got '", preset, "'"));
  }
  return config;
}

}  // namespace radarplace::model
