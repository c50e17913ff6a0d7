#include "lib/radar/scan_odometry.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace radarplace::radar {
namespace {

struct Trial {
  double yaw = 0;
  cv::Point2d shift;  // current relative to previous, pixels (x = columns, y = rows)
  double response = 0;
};

// Where a parabola through three equally spaced samples peaks, in steps from the middle
// one, clamped to ±limit; 0 when the samples do not bulge upwards (no peak in between).
double ParabolaPeak(double before, double centre, double after, double limit) {
  const double denom = before - 2 * centre + after;
  if (!(denom < 0)) return 0.0;
  return std::clamp(0.5 * (before - after) / denom, -limit, limit);
}

// The windowed image's spectrum.
cv::Mat Spectrum(const cv::Mat& image, const cv::Mat& window) {
  cv::Mat windowed, spectrum;
  cv::multiply(image, window, windowed);
  cv::dft(windowed, spectrum, cv::DFT_COMPLEX_OUTPUT);
  return spectrum;
}

// Phase correlation of two spectra: the shift s with b(x) ≈ a(x − s), and the height of
// the normalised correlation peak (summed over the 3×3 cells around it, as a sub-pixel
// peak spreads over its neighbours).
void Correlate(const cv::Mat& a, const cv::Mat& b, cv::Mat* scratch, Trial* t) {
  cv::Mat& cross = scratch[0];
  cv::mulSpectrums(b, a, cross, 0, /*conjB=*/true);
  std::vector<cv::Mat> parts(2);
  cv::split(cross, parts);
  cv::Mat magnitude;
  cv::magnitude(parts[0], parts[1], magnitude);
  magnitude += 1e-12f;
  cv::divide(parts[0], magnitude, parts[0]);
  cv::divide(parts[1], magnitude, parts[1]);
  cv::merge(parts, cross);
  cv::Mat& surface = scratch[1];
  cv::idft(cross, surface, cv::DFT_REAL_OUTPUT | cv::DFT_SCALE);
  cv::Point peak;
  cv::minMaxLoc(surface, nullptr, nullptr, nullptr, &peak);
  const int rows = surface.rows, cols = surface.cols;
  auto at = [&](int y, int x) {
    return static_cast<double>(surface.at<float>((y + rows) % rows, (x + cols) % cols));
  };
  double sum = 0;
  for (int dy = -1; dy <= 1; ++dy) {
    for (int dx = -1; dx <= 1; ++dx) sum += at(peak.y + dy, peak.x + dx);
  }
  // Sub-pixel: a parabola through the peak and its two neighbours, per axis (the
  // correlation of blurred radar returns is a smooth peak, not a sampled impulse).
  const double centre = at(peak.y, peak.x);
  double px = peak.x + ParabolaPeak(at(peak.y, peak.x - 1), centre, at(peak.y, peak.x + 1), 0.5);
  double py = peak.y + ParabolaPeak(at(peak.y - 1, peak.x), centre, at(peak.y + 1, peak.x), 0.5);
  // Shifts beyond half the image are negative shifts (the surface wraps around).
  if (px > cols / 2.0) px -= cols;
  if (py > rows / 2.0) py -= rows;
  t->shift = cv::Point2d(px, py);
  t->response = std::isfinite(sum) ? std::clamp(sum, 0.0, 1.0) : 0.0;
}

}  // namespace

ScanOdometry::ScanOdometry(int width, double metres_per_pixel, const ScanOdometryOptions& options)
    : width_(width), metres_per_pixel_(metres_per_pixel), options_(options) {}

// One resolution of the pair: the previous image's spectrum, the current image, and
// what a trial at a yaw needs.
class Level {
 public:
  Level(const cv::Mat& prev, const cv::Mat& cur) : cur_(cur) {
    cv::createHanningWindow(window_, cur.size(), CV_32F);
    prev_spectrum_ = Spectrum(prev, window_);
    // The sensor sits between the two centre pixels for even widths (cartesian.h).
    centre_ = cv::Point2f(0.5f * static_cast<float>(cur.cols - 1),
                          0.5f * static_cast<float>(cur.rows - 1));
  }

  Trial At(double yaw) {
    Trial t;
    t.yaw = yaw;
    const cv::Mat* turned = &cur_;
    if (yaw != 0) {
      // Undo the turn: after a right turn (yaw > 0) the world appears rotated to the
      // left, so the current image is rotated back (OpenCV's positive angle turns the
      // image counter-clockwise on screen, where row 0 is ahead and columns grow to the right).
      const cv::Mat m = cv::getRotationMatrix2D(centre_, -yaw * 180.0 / M_PI, 1.0);
      cv::warpAffine(cur_, rotated_, m, cur_.size(), cv::INTER_LINEAR, cv::BORDER_CONSTANT, 0);
      turned = &rotated_;
    }
    Correlate(prev_spectrum_, Spectrum(*turned, window_), scratch_, &t);
    return t;
  }

 private:
  cv::Mat cur_, window_, prev_spectrum_, rotated_, scratch_[2];
  cv::Point2f centre_;
};

std::optional<ScanMotion> ScanOdometry::Estimate(const float* previous, const float* current) const {
  const int w = width_;
  if (w < 8 || previous == nullptr || current == nullptr) return std::nullopt;
  const cv::Mat prev(w, w, CV_32F, const_cast<float*>(previous));
  const cv::Mat cur(w, w, CV_32F, const_cast<float*>(current));
  Level full(prev, cur);
  // The yaw fan runs at half resolution when the image is large enough (a quarter of
  // the pixels; rotation shows as well there), then the translation is read at full
  // resolution at the chosen yaw.
  std::optional<Level> half;
  if (w >= 128) {  // a half-resolution image under 64 px blurs the fan's peaks together
    cv::Mat prev_half, cur_half;
    cv::pyrDown(prev, prev_half);
    cv::pyrDown(cur, cur_half);
    half.emplace(prev_half, cur_half);
  }
  Level& coarse = half ? *half : full;

  const double step = std::max(1e-3, options_.yaw_step_rad);
  const int n = static_cast<int>(std::floor(options_.max_yaw_change_rad / step));
  std::vector<Trial> fan;
  fan.reserve(2 * n + 1);
  for (int k = -n; k <= n; ++k) fan.push_back(coarse.At(k * step));
  size_t best = 0;
  for (size_t i = 1; i < fan.size(); ++i) {
    if (fan[i].response > fan[best].response) best = i;
  }
  double yaw = fan[best].yaw;
  if (best > 0 && best + 1 < fan.size()) {  // parabola through the peak heights around it
    yaw += ParabolaPeak(fan[best - 1].response, fan[best].response, fan[best + 1].response, 0.5) *
           step;
  }
  // Full resolution: a finer parabola around the coarse yaw (the coarse one is biased
  // by a fraction of a step), then the translation at the refined yaw.
  Trial chosen = full.At(yaw);
  if (half) {
    const double h = step / 3;
    const Trial before = full.At(yaw - h), after = full.At(yaw + h);
    if (before.response - 2 * chosen.response + after.response < 0) {
      const double offset = ParabolaPeak(before.response, chosen.response, after.response, 1.0);
      if (std::abs(offset) > 0.05) {
        const Trial refined = full.At(yaw + offset * h);
        if (refined.response >= chosen.response) chosen = refined;
      }
    } else {
      for (const Trial& t : {before, after}) {
        if (t.response > chosen.response) chosen = t;
      }
    }
  }
  if (chosen.response < options_.min_response) return std::nullopt;
  const double limit = options_.max_shift_share * w;
  if (std::abs(chosen.shift.x) > limit || std::abs(chosen.shift.y) > limit) return std::nullopt;

  // Driving ahead moves the scene towards the back of the image (rows grow), so the
  // current image is the previous one shifted by +forward/mpp rows; driving right moves
  // it left (columns shrink).
  ScanMotion motion;
  motion.forward_m = chosen.shift.y * metres_per_pixel_;
  motion.right_m = -chosen.shift.x * metres_per_pixel_;
  motion.distance_m = std::hypot(motion.forward_m, motion.right_m);
  motion.yaw_change_rad = chosen.yaw;
  motion.response = chosen.response;
  return motion;
}

}  // namespace radarplace::radar
