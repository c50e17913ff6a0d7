#include "lib/radar/png_file.h"

#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "absl/strings/str_cat.h"
#include "lib/common/env.h"

namespace radarplace::radar::internal {

namespace {

// OpenCV picks a decoder by the content, not the name: bytes that look like DICOM,
// JPEG 2000 or TIFF reach those codecs, and one of them (gdcm) aborts the process on
// malformed input. Only PNG is a radar format, so nothing else is handed to OpenCV.
constexpr unsigned char kPngSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};

bool HasPngSignature(const char* bytes, size_t size) {
  return size >= sizeof(kPngSignature) && std::memcmp(bytes, kPngSignature, sizeof(kPngSignature)) == 0;
}

// The grey image in `image` (already decoded), or why it is not one; `what` names it.
absl::StatusOr<GreyImage> ToGreyImage(const cv::Mat& image, const std::string& what) {
  if (image.empty()) {
    return absl::DataLossError(
        absl::StrCat(what, ": cannot decode image (not a PNG, or truncated)"));
  }
  if (image.depth() != CV_8U || image.channels() != 1) {
    return absl::InvalidArgumentError(absl::StrCat(
        what, ": expected an 8-bit single-channel (grey) PNG, got ", image.channels(),
        " channel(s) of ", image.elemSize1() * 8, "-bit samples"));
  }
  GreyImage out;
  out.rows = image.rows;
  out.cols = image.cols;
  out.pixels.resize(static_cast<size_t>(image.rows) * image.cols);
  for (int r = 0; r < image.rows; ++r) {
    std::memcpy(out.pixels.data() + static_cast<size_t>(r) * image.cols, image.ptr<uint8_t>(r),
                image.cols);
  }
  return out;
}

}  // namespace

absl::StatusOr<GreyImage> ReadGreyPng(const std::string& path) {
  struct stat st;
  if (::stat(path.c_str(), &st) != 0) {
    return absl::NotFoundError(absl::StrCat(path, ": no such file (", std::strerror(errno), ")"));
  }
  if (!S_ISREG(st.st_mode)) {
    return absl::InvalidArgumentError(absl::StrCat(path, ": not a regular file"));
  }
  {
    char head[sizeof(kPngSignature)] = {};
    std::FILE* f = std::fopen(path.c_str(), "rb");
    const size_t got = f != nullptr ? std::fread(head, 1, sizeof(head), f) : 0;
    if (f != nullptr) std::fclose(f);
    if (!HasPngSignature(head, got)) {
      return absl::DataLossError(absl::StrCat(path, ": not a PNG (no PNG signature)"));
    }
  }
  cv::Mat image;
  try {
    image = cv::imread(path, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    return absl::DataLossError(absl::StrCat(path, ": cannot decode image: ", e.what()));
  }
  return ToGreyImage(image, path);
}

absl::StatusOr<GreyImage> DecodeGreyPng(const std::string& bytes, const std::string& what) {
  if (!HasPngSignature(bytes.data(), bytes.size())) {
    return absl::DataLossError(absl::StrCat(what, ": not a PNG (no PNG signature)"));
  }
  cv::Mat image;
  try {
    const cv::Mat buffer(1, static_cast<int>(bytes.size()), CV_8UC1,
                         const_cast<char*>(bytes.data()));
    image = cv::imdecode(buffer, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    return absl::DataLossError(absl::StrCat(what, ": cannot decode image: ", e.what()));
  }
  return ToGreyImage(image, what);
}

namespace {

// Encodes `image` with `params` and moves the bytes into place via a temporary file.
absl::Status EncodeAndWriteAtomically(const std::string& path, const cv::Mat& image,
                                      const std::vector<int>& params) {
  std::vector<uchar> encoded;
  try {
    if (!cv::imencode(".png", image, encoded, params)) {
      return absl::InternalError(absl::StrCat(path, ": PNG encoding failed"));
    }
  } catch (const cv::Exception& e) {
    return absl::InternalError(absl::StrCat(path, ": PNG encoding failed: ", e.what()));
  }
  return Env::Default()->WriteFileAtomically(
      path, std::string_view(reinterpret_cast<const char*>(encoded.data()), encoded.size()));
}

}  // namespace

absl::Status WriteGreyPngAtomically(const std::string& path, const uint8_t* pixels, int rows,
                                    int cols, int compression) {
  // cv::Mat over the caller's bytes: no copy before encoding.
  const cv::Mat image(rows, cols, CV_8UC1, const_cast<uint8_t*>(pixels));
  std::vector<int> params;
  if (compression != kPngFastPreset) params = {cv::IMWRITE_PNG_COMPRESSION, compression};
  return EncodeAndWriteAtomically(path, image, params);
}

}  // namespace radarplace::radar::internal

namespace radarplace::radar {

absl::Status WritePng(const std::string& path, const cv::Mat& image) {
  return internal::EncodeAndWriteAtomically(path, image, {});
}

}  // namespace radarplace::radar
