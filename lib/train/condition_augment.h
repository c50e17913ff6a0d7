// Condition augmentation of training images: what changes between two drives past one
// place, applied to each image of a batch on its own.
//
// The paper's positives are temporally proximal scans of one foray, so an instance and
// its positive share everything a drive fixes: receiver gain and noise floor, how
// strongly vegetation scatters, which cars are parked and which vehicles pass. The
// instance loss never has to ignore any of it, yet a map and a query differ in all of
// it. This adds that variation to both views of every instance:
//   gain       every pixel moves by one uniform offset in [−gain, +gain] dB
//              (8-bit log power: 2 counts per dB, image value = counts / 255);
//   contrast   returns above the image's noise floor (its median) are scaled about it
//              by a factor uniform in [1 − contrast, 1 + contrast];
//   occluders  up to `occluders` boxes, sides uniform in [occluder_min_m, occluder_max_m],
//              are set to the noise floor (an object present on one drive only).
// Torch-free; deterministic in its seed.
#pragma once

#include <cstdint>

#include "absl/status/status.h"

namespace radarplace::train {

struct ConditionAugmentOptions {
  double gain_db = 0;        // 0: no gain change
  double contrast = 0;       // 0: no contrast change; < 1
  int occluders = 0;         // 0: none
  double occluder_min_m = 2;
  double occluder_max_m = 10;

  bool enabled() const { return gain_db > 0 || contrast > 0 || occluders > 0; }
  // The settings of `radarplace train --augment`.
  static ConditionAugmentOptions Standard();
  // Errors name the field: negative values, contrast ≥ 1, min > max.
  absl::Status Validate() const;
};

// Augments one W×W image (values in [0, 1], `metres_per_pixel` per pixel) in place.
void AugmentConditions(float* image, int w, double metres_per_pixel,
                       const ConditionAugmentOptions& options, uint64_t seed);

}  // namespace radarplace::train
