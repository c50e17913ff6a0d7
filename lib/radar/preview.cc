#include "lib/radar/preview.h"

#include <algorithm>
#include <cmath>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "absl/strings/str_cat.h"
#include "lib/radar/png_file.h"

namespace radarplace::radar {
namespace {

constexpr int kRuleWidth = 2;

// Maps [0, percentile] of `image` (float, ≥ 0) to 0..255.
cv::Mat Stretch(const cv::Mat& image) {
  std::vector<float> values(image.begin<float>(), image.end<float>());
  const size_t k = std::min(values.size() - 1, static_cast<size_t>(values.size() * 0.995));
  std::nth_element(values.begin(), values.begin() + k, values.end());
  const float top = values[k] > 0 ? values[k] : 1.0f;
  cv::Mat out;
  image.convertTo(out, CV_8U, 255.0 / top);  // saturates above the percentile
  return out;
}

}  // namespace

absl::StatusOr<PreviewImage> RenderScanPreview(const PolarScan& scan,
                                               const CartesianGeometry& geometry) {
  if (absl::Status valid = scan.Validate(); !valid.ok()) return valid;
  if (geometry.width < 2 || !(geometry.metres_per_pixel > 0)) {
    return absl::InvalidArgumentError(absl::StrCat("preview: width ", geometry.width,
                                                   " and resolution ", geometry.metres_per_pixel,
                                                   " must be ≥ 2 px and > 0 m"));
  }
  const int w = geometry.width;
  const cv::Mat polar_bytes(scan.num_azimuths(), scan.num_bins, CV_8UC1,
                            const_cast<uint8_t*>(scan.power.data()));
  cv::Mat polar_float, polar_small;
  polar_bytes.convertTo(polar_float, CV_32F, 1.0 / 255);
  cv::resize(polar_float, polar_small, cv::Size(w, w), 0, 0, cv::INTER_AREA);

  std::vector<float> cart = PolarToCartesian::ForScan(geometry, scan).Convert(scan);
  const cv::Mat cart_img(w, w, CV_32F, cart.data());

  cv::Mat canvas(w, 2 * w + kRuleWidth, CV_8UC1, cv::Scalar(255));
  Stretch(polar_small).copyTo(canvas(cv::Rect(0, 0, w, w)));
  Stretch(cart_img).copyTo(canvas(cv::Rect(w + kRuleWidth, 0, w, w)));
  PreviewImage out;
  out.rows = canvas.rows;
  out.cols = canvas.cols;
  out.pixels.assign(canvas.data, canvas.data + canvas.total());
  return out;
}

absl::Status WriteScanPreview(const PolarScan& scan, const CartesianGeometry& geometry,
                              const std::string& path) {
  absl::StatusOr<PreviewImage> image = RenderScanPreview(scan, geometry);
  if (!image.ok()) return image.status();
  return internal::WriteGreyPngAtomically(path, image->pixels.data(), image->rows, image->cols,
                                          /*compression=*/6);
}

}  // namespace radarplace::radar
