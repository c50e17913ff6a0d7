#include "lib/radar/mulran_png.h"

#include <cmath>

#include "absl/strings/str_cat.h"
#include "lib/radar/png_file.h"

namespace radarplace::radar {

namespace {

absl::StatusOr<PolarScan> FromMulRanImage(const internal::GreyImage* image, int64_t timestamp_us,
                                          const std::string& path) {
  // Transposed layout: image rows are range bins, image columns are azimuths.
  const int bins = image->rows;
  const int azimuths = image->cols;
  if (azimuths < 2 || bins < 1) {
    return absl::InvalidArgumentError(absl::StrCat(
        path, ": MulRan polar image is ", bins, " x ", azimuths,
        " (rows x columns), expected range bins x azimuths (", kMulRanBins, " x 400)"));
  }
  PolarScan scan = MakeEmptyScan(azimuths, bins, kMulRanRangeResolutionM, timestamp_us);
  const uint8_t* src = image->pixels.data();
  for (int b = 0; b < bins; ++b) {
    const uint8_t* image_row = src + static_cast<size_t>(b) * azimuths;
    for (int a = 0; a < azimuths; ++a) scan.row(a)[b] = image_row[a];
  }
  return scan;
}

}  // namespace

absl::StatusOr<PolarScan> ReadMulRanScan(const std::string& path, int64_t timestamp_us) {
  absl::StatusOr<internal::GreyImage> image = internal::ReadGreyPng(path);
  if (!image.ok()) return image.status();
  return FromMulRanImage(&*image, timestamp_us, path);
}

absl::StatusOr<PolarScan> DecodeMulRanPng(const std::string& png_bytes, int64_t timestamp_us,
                                          const std::string& what) {
  absl::StatusOr<internal::GreyImage> image = internal::DecodeGreyPng(png_bytes, what);
  if (!image.ok()) return image.status();
  return FromMulRanImage(&*image, timestamp_us, what);
}

}  // namespace radarplace::radar
