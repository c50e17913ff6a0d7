#include "lib/radar/oxford_png.h"

#include <cmath>

#include "absl/strings/str_cat.h"
#include "lib/radar/png_file.h"

namespace radarplace::radar {
namespace {

// OpenCV's speed preset (zlib level 1, RLE strategy, SUB filter only): the simulator
// writes thousands of 1.5 MB scans, and an explicit level 1 with libpng's adaptive
// filters measured 2.5x slower for the same size (bench/radar/oxford_io_bench.cc).
constexpr int kPngCompression = internal::kPngFastPreset;

// Little-endian field access, independent of the host's byte order.
int64_t LoadInt64Le(const uint8_t* p) {
  uint64_t v = 0;
  for (int i = 7; i >= 0; --i) v = (v << 8) | p[i];
  return static_cast<int64_t>(v);
}
void StoreInt64Le(int64_t value, uint8_t* p) {
  uint64_t v = static_cast<uint64_t>(value);
  for (int i = 0; i < 8; ++i, v >>= 8) p[i] = static_cast<uint8_t>(v & 0xff);
}

}  // namespace

uint16_t EncoderCountForAngle(double angle_rad) {
  const double counts = std::nearbyint(angle_rad / (2.0 * M_PI) * kOxfordEncoderSize);
  const double wrapped = std::fmod(counts, kOxfordEncoderSize);
  return static_cast<uint16_t>(wrapped < 0 ? wrapped + kOxfordEncoderSize : wrapped);
}

double AngleForEncoderCount(uint16_t count) {
  // The SDK's formula, count / 5600 · 2π (it then rounds to float32).
  return count / kOxfordEncoderSize * 2.0 * M_PI;
}

absl::StatusOr<PolarScan> DecodeOxfordRows(const uint8_t* pixels, int rows, int cols,
                                           int64_t timestamp_us, const std::string& what) {
  if (rows < 2) {
    return absl::InvalidArgumentError(absl::StrCat(
        what, ": Oxford polar image has ", rows, " rows, expected one per azimuth (",
        kOxfordAzimuths, " for the CTS350-X, at least 2)"));
  }
  if (cols <= kOxfordMetadataColumns) {
    return absl::InvalidArgumentError(
        absl::StrCat(what, ": Oxford polar image has ", cols, " columns, expected ",
                     kOxfordMetadataColumns, " metadata columns plus range bins (",
                     kOxfordMetadataColumns + kOxfordBins, " for the CTS350-X)"));
  }
  PolarScan scan;
  scan.num_bins = cols - kOxfordMetadataColumns;
  scan.range_resolution_m = kOxfordRangeResolutionM;
  scan.azimuth_timestamps_us.resize(rows);
  scan.azimuths_rad.resize(rows);
  scan.valid.resize(rows);
  scan.power.resize(static_cast<size_t>(rows) * scan.num_bins);
  for (int a = 0; a < rows; ++a) {
    const uint8_t* src = pixels + static_cast<size_t>(a) * cols;
    scan.azimuth_timestamps_us[a] = LoadInt64Le(src);
    scan.azimuths_rad[a] = AngleForEncoderCount(static_cast<uint16_t>(src[8] | (src[9] << 8)));
    scan.valid[a] = src[10];
    std::copy(src + kOxfordMetadataColumns, src + cols, scan.row(a));
  }
  scan.timestamp_us = timestamp_us != 0 ? timestamp_us : scan.azimuth_timestamps_us[0];
  return scan;
}

absl::StatusOr<PolarScan> ReadOxfordScan(const std::string& path, int64_t timestamp_us) {
  absl::StatusOr<internal::GreyImage> image = internal::ReadGreyPng(path);
  if (!image.ok()) return image.status();
  return DecodeOxfordRows(image->pixels.data(), image->rows, image->cols, timestamp_us, path);
}

absl::StatusOr<PolarScan> DecodeOxfordPng(const std::string& png_bytes, int64_t timestamp_us,
                                          const std::string& what) {
  absl::StatusOr<internal::GreyImage> image = internal::DecodeGreyPng(png_bytes, what);
  if (!image.ok()) return image.status();
  return DecodeOxfordRows(image->pixels.data(), image->rows, image->cols, timestamp_us, what);
}

absl::Status WriteOxfordScan(const std::string& path, const PolarScan& scan) {
  if (absl::Status valid = scan.Validate(); !valid.ok()) {
    return absl::InvalidArgumentError(absl::StrCat(path, ": not written: ", valid.message()));
  }
  const int rows = scan.num_azimuths();
  const int cols = kOxfordMetadataColumns + scan.num_bins;
  std::vector<uint8_t> pixels(static_cast<size_t>(rows) * cols);
  for (int a = 0; a < rows; ++a) {
    uint8_t* dst = pixels.data() + static_cast<size_t>(a) * cols;
    StoreInt64Le(scan.azimuth_timestamps_us[a], dst);
    const uint16_t count = EncoderCountForAngle(scan.azimuths_rad[a]);
    dst[8] = static_cast<uint8_t>(count & 0xff);
    dst[9] = static_cast<uint8_t>(count >> 8);
    dst[10] = scan.valid[a];
    std::copy(scan.row(a), scan.row(a) + scan.num_bins, dst + kOxfordMetadataColumns);
  }
  return internal::WriteGreyPngAtomically(path, pixels.data(), rows, cols, kPngCompression);
}

}  // namespace radarplace::radar
