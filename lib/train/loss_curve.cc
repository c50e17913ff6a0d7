#include "lib/train/loss_curve.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "lib/radar/png_file.h"

namespace radarplace::train {

absl::Status DrawLossCurve(const std::vector<double>& losses, int steps_per_epoch,
                           const std::string& title, const std::string& path,
                           const std::vector<std::pair<int64_t, double>>& validation,
                           std::optional<double> initial_recall) {
  if (losses.empty()) return absl::InvalidArgumentError("loss curve: no losses to draw");
  const int width = 900, height = 450, left = 70, right = validation.empty() ? 20 : 60,
            top = 40, bottom = 50;
  cv::Mat img(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  double lo = *std::min_element(losses.begin(), losses.end());
  double hi = *std::max_element(losses.begin(), losses.end());
  if (hi - lo < 1e-9) {
    lo -= 0.5;
    hi += 0.5;
  }
  const int n = static_cast<int>(losses.size());
  auto px = [&](double i) {
    return left + static_cast<int>(std::lround((n > 1 ? i / (n - 1) : 0.5) * (width - left - right)));
  };
  auto py = [&](double v) {
    return top + static_cast<int>(std::lround((hi - v) / (hi - lo) * (height - top - bottom)));
  };
  const cv::Scalar axis(0, 0, 0), grey(190, 190, 190), blue(200, 90, 20), epoch(120, 200, 120);
  if (steps_per_epoch > 0) {
    for (int s = steps_per_epoch; s < n; s += steps_per_epoch) {
      cv::line(img, {px(s), top}, {px(s), height - bottom}, epoch, 1);
    }
  }
  // Running mean over a window of ~7% of the run (at least 1 step).
  const int window = std::max(1, n / 15);
  std::vector<cv::Point> raw, mean;
  double sum = 0;
  for (int i = 0; i < n; ++i) {
    raw.emplace_back(px(i), py(losses[i]));
    sum += losses[i];
    if (i >= window) sum -= losses[i - window];
    mean.emplace_back(px(i), py(sum / std::min(i + 1, window)));
  }
  cv::polylines(img, raw, false, grey, 1, cv::LINE_AA);
  cv::polylines(img, mean, false, blue, 2, cv::LINE_AA);
  const auto font = cv::FONT_HERSHEY_SIMPLEX;
  if (!validation.empty()) {
    const cv::Scalar green(40, 150, 40);
    auto pr = [&](double recall) {
      return top + static_cast<int>(std::lround((1.0 - recall) * (height - top - bottom)));
    };
    if (initial_recall) {
      const cv::Scalar pale(100, 175, 100);
      const int y = pr(std::clamp(*initial_recall, 0.0, 1.0));
      for (int x = left; x < width - right; x += 12) {
        cv::line(img, {x, y}, {std::min(x + 6, width - right), y}, pale, 1, cv::LINE_AA);
      }
      cv::putText(img, absl::StrFormat("initial weights %.3f", *initial_recall),
                  {left + 6, y - 5}, font, 0.42, pale, 1, cv::LINE_AA);
    }
    std::vector<cv::Point> points;
    for (const auto& [step, recall] : validation) {
      points.emplace_back(px(static_cast<double>(step)), pr(recall));
      cv::circle(img, points.back(), 3, green, cv::FILLED, cv::LINE_AA);
    }
    cv::polylines(img, points, false, green, 2, cv::LINE_AA);
    cv::line(img, {width - right, top}, {width - right, height - bottom}, green, 1);
    for (int k = 0; k <= 4; ++k) {
      const double v = k / 4.0;
      cv::line(img, {width - right, pr(v)}, {width - right + 5, pr(v)}, green, 1);
      cv::putText(img, absl::StrFormat("%.2f", v), {width - right + 8, pr(v) + 5}, font, 0.45,
                  green, 1, cv::LINE_AA);
    }
    const auto best = std::max_element(validation.begin(), validation.end(),
                                       [](const auto& a, const auto& b) { return a.second < b.second; });
    cv::putText(img, absl::StrFormat("green: held-out R@1, best %.3f @ %d", best->second,
                                     static_cast<int>(best->first) + 1),
                {width - right - 310, height - 15}, font, 0.45, green, 1, cv::LINE_AA);
  }
  cv::line(img, {left, top}, {left, height - bottom}, axis, 1);
  cv::line(img, {left, height - bottom}, {width - right, height - bottom}, axis, 1);
  for (int k = 0; k <= 4; ++k) {
    const double v = lo + (hi - lo) * k / 4.0;
    cv::line(img, {left - 5, py(v)}, {left, py(v)}, axis, 1);
    cv::putText(img, absl::StrFormat("%.3g", v), {5, py(v) + 5}, font, 0.45, axis, 1, cv::LINE_AA);
  }
  cv::putText(img, "0", {left - 4, height - bottom + 18}, font, 0.45, axis, 1, cv::LINE_AA);
  cv::putText(img, absl::StrCat(n, " steps"), {width - right - 90, height - bottom + 18}, font,
              0.45, axis, 1, cv::LINE_AA);
  cv::putText(img, title, {left, 25}, font, 0.55, axis, 1, cv::LINE_AA);
  cv::putText(img, absl::StrFormat("first %.4f  last %.4f  (blue: running mean of %d)",
                                   losses.front(), losses.back(), window),
              {left, height - 15}, font, 0.45, axis, 1, cv::LINE_AA);
  return radar::WritePng(path, img);
}

}  // namespace radarplace::train
