#include "lib/train/condition_augment.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "absl/strings/str_cat.h"
#include "lib/common/unit_interval.h"

namespace radarplace::train {
namespace {

// The 8-bit log-power scale of the image: 2 counts per dB, value = counts / 255.
constexpr double kValuePerDb = 2.0 / 255.0;

// mt19937_64 is fully specified by the standard and UnitInterval is exact, so a seed
// gives the same image everywhere.
double UniformIn(std::mt19937_64& rng, double lo, double hi) {
  return lo + (hi - lo) * UnitInterval(rng());
}

// The image's median. Loader threads call this for every training image, so each
// keeps one scratch buffer instead of allocating a copy per image.
float NoiseFloor(const float* image, size_t n) {
  thread_local std::vector<float> scratch;
  scratch.assign(image, image + n);
  auto mid = scratch.begin() + static_cast<std::ptrdiff_t>(n / 2);
  std::nth_element(scratch.begin(), mid, scratch.end());
  return *mid;
}

}  // namespace

ConditionAugmentOptions ConditionAugmentOptions::Standard() {
  ConditionAugmentOptions o;
  o.gain_db = 3;
  o.contrast = 0.25;
  o.occluders = 6;
  o.occluder_min_m = 2;
  o.occluder_max_m = 10;
  return o;
}

absl::Status ConditionAugmentOptions::Validate() const {
  if (!(gain_db >= 0 && gain_db <= 60)) {
    return absl::InvalidArgumentError(
        absl::StrCat("augment gain_db: expected 0 to 60 dB, got ", gain_db));
  }
  if (!(contrast >= 0 && contrast < 1)) {
    return absl::InvalidArgumentError(
        absl::StrCat("augment contrast: expected a factor in [0, 1), got ", contrast));
  }
  if (occluders < 0 || occluders > 1000) {
    return absl::InvalidArgumentError(
        absl::StrCat("augment occluders: expected 0 to 1000, got ", occluders));
  }
  if (!(occluder_min_m > 0 && occluder_max_m >= occluder_min_m)) {
    return absl::InvalidArgumentError(
        absl::StrCat("augment occluder sizes: expected 0 < min <= max metres, got ",
                     occluder_min_m, " and ", occluder_max_m));
  }
  return absl::OkStatus();
}

void AugmentConditions(float* image, int w, double metres_per_pixel,
                       const ConditionAugmentOptions& options, uint64_t seed) {
  if (!options.enabled() || w <= 0) return;
  std::mt19937_64 rng(seed);
  const size_t n = static_cast<size_t>(w) * w;
  const float floor = NoiseFloor(image, n);
  const float gain = static_cast<float>(
      options.gain_db > 0 ? UniformIn(rng, -options.gain_db, options.gain_db) * kValuePerDb : 0.0);
  const float scale = static_cast<float>(
      options.contrast > 0 ? UniformIn(rng, 1 - options.contrast, 1 + options.contrast) : 1.0);
  for (size_t i = 0; i < n; ++i) {
    float v = image[i];
    if (v > floor) v = floor + (v - floor) * scale;
    image[i] = std::clamp(v + gain, 0.f, 1.f);
  }
  const int boxes = options.occluders > 0
                        ? static_cast<int>(rng() % static_cast<uint64_t>(options.occluders + 1))
                        : 0;
  const float fill = std::clamp(floor + gain, 0.f, 1.f);
  for (int b = 0; b < boxes; ++b) {
    auto side = [&] {
      const double m = UniformIn(rng, options.occluder_min_m, options.occluder_max_m);
      return std::clamp(static_cast<int>(std::lround(m / metres_per_pixel)), 1, w);
    };
    const int bw = side(), bh = side();
    const int c0 = static_cast<int>(rng() % static_cast<uint64_t>(w - bw + 1));
    const int r0 = static_cast<int>(rng() % static_cast<uint64_t>(w - bh + 1));
    for (int r = r0; r < r0 + bh; ++r) std::fill_n(image + static_cast<size_t>(r) * w + c0, bw, fill);
  }
}

}  // namespace radarplace::train
