// Shared PNG plumbing for the radar readers and writers (and the figures every tool
// draws): decode a file into an 8-bit single-channel image with errors that name the
// file, and write an encoded image atomically (temporary file in the same folder, then
// rename), so a reader never sees a partial file.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace cv {
class Mat;
}

namespace radarplace::radar {

// Writes an 8-bit grey, BGR or BGRA image as a PNG at `path`, atomically. Errors name
// the path: an image OpenCV cannot encode, a folder that cannot be written.
absl::Status WritePng(const std::string& path, const cv::Mat& image);

}  // namespace radarplace::radar

namespace radarplace::radar::internal {

struct GreyImage {
  int rows = 0;
  int cols = 0;
  std::vector<uint8_t> pixels;  // rows × cols, row-major
};

// Reads `path` as an 8-bit grey PNG. Errors: NotFound when the file is missing,
// DataLoss when it does not decode, InvalidArgument for another depth or channel count.
absl::StatusOr<GreyImage> ReadGreyPng(const std::string& path);
// The same from the encoded bytes in memory; `what` names them in errors.
absl::StatusOr<GreyImage> DecodeGreyPng(const std::string& bytes, const std::string& what);

// `compression` value selecting OpenCV's speed-tuned PNG settings (level 1, RLE, SUB filter).
inline constexpr int kPngFastPreset = -1;

// Encodes rows × cols grey bytes as PNG (zlib level `compression`, 0–9, or kPngFastPreset)
// and writes it to `path` via a temporary file and rename, so readers never see a partial file.
absl::Status WriteGreyPngAtomically(const std::string& path, const uint8_t* pixels, int rows,
                                    int cols, int compression);

}  // namespace radarplace::radar::internal
