#include "lib/eval/miss_figure.h"

#include <algorithm>
#include <array>
#include <cmath>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "absl/strings/str_cat.h"
#include "lib/radar/png_file.h"

namespace radarplace::eval {
namespace {

constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
constexpr int kSide = 760;                 // longest side of the drawing area, pixels
constexpr int kMargin = 20, kTop = 40, kLegend = 92;

struct Style {
  RecallAtOneOutcome outcome;
  const char* label;
  cv::Scalar colour;  // BGR
  int radius;
};
// Hits small and pale, so the misses stand out.
const std::array<Style, 4> kStyles = {{
    {RecallAtOneOutcome::kHit, "hit", cv::Scalar(150, 210, 150), 2},
    {RecallAtOneOutcome::kAnsweredByOtherCategory, "answered by the other category's pass",
     cv::Scalar(0, 140, 255), 4},
    {RecallAtOneOutcome::kAnswerNear, "answer within twice the boundary", cv::Scalar(0, 200, 230),
     4},
    {RecallAtOneOutcome::kAnswerFar, "answer farther (line to it)", cv::Scalar(0, 0, 220), 4},
}};

}  // namespace

absl::Status WriteMissMapFigure(const MatrixInput& input,
                                const std::vector<QueryOutcome>& outcomes,
                                const std::string& title, const std::string& path) {
  const int64_t nq = input.num_queries(), nm = input.num_map();
  if (static_cast<int64_t>(outcomes.size()) != nq) {
    return absl::InvalidArgumentError(absl::StrCat(path, ": ", outcomes.size(),
                                                   " outcomes for ", nq, " queries"));
  }
  // Bounds over both drives; x is northing (up), y easting (right).
  const auto finite = [](const radar::Pose2D& p) {
    return std::isfinite(p.x) && std::isfinite(p.y);
  };
  double min_e = 0, max_e = 0, min_n = 0, max_n = 0;
  bool any = false;
  for (const auto* poses : {input.map_poses, input.query_poses}) {
    for (const radar::Pose2D& p : *poses) {
      if (!finite(p)) continue;
      if (!any) min_e = max_e = p.y, min_n = max_n = p.x;
      any = true;
      min_e = std::min(min_e, p.y), max_e = std::max(max_e, p.y);
      min_n = std::min(min_n, p.x), max_n = std::max(max_n, p.x);
    }
  }
  const double span = std::max({max_e - min_e, max_n - min_n, 1.0});
  const double s = kSide / span;
  const int w = static_cast<int>(std::lround((max_e - min_e) * s)) + 1;
  const int h = static_cast<int>(std::lround((max_n - min_n) * s)) + 1;
  cv::Mat img(kTop + h + 2 * kMargin + kLegend, std::max(w + 2 * kMargin, 520), CV_8UC3,
              cv::Scalar(255, 255, 255));
  const auto at = [&](const radar::Pose2D& p) {
    return cv::Point(kMargin + static_cast<int>(std::lround((p.y - min_e) * s)),
                     kTop + kMargin + static_cast<int>(std::lround((max_n - p.x) * s)));
  };
  for (const radar::Pose2D& p : *input.map_poses) {
    if (finite(p)) cv::circle(img, at(p), 2, cv::Scalar(170, 170, 170), cv::FILLED, cv::LINE_AA);
  }
  std::array<int64_t, kStyles.size()> counts{};
  // Hits first, then each kind of miss over them, far misses (with their lines) last.
  for (size_t k = 0; k < kStyles.size(); ++k) {
    for (int64_t i = 0; i < nq; ++i) {
      const QueryOutcome& o = outcomes[i];
      if (o.outcome != kStyles[k].outcome) continue;
      ++counts[k];
      if (!finite((*input.query_poses)[i])) continue;
      const cv::Point q = at((*input.query_poses)[i]);
      if (o.outcome == RecallAtOneOutcome::kAnswerFar && o.answer >= 0 && o.answer < nm &&
          finite((*input.map_poses)[o.answer])) {
        cv::line(img, q, at((*input.map_poses)[o.answer]), cv::Scalar(120, 120, 240), 1,
                 cv::LINE_AA);
      }
      cv::circle(img, q, kStyles[k].radius, kStyles[k].colour, cv::FILLED, cv::LINE_AA);
    }
  }
  // A long title is drawn smaller, not cut off.
  double title_scale = 0.55;
  while (title_scale > 0.3 &&
         cv::getTextSize(title, kFont, title_scale, 2, nullptr).width > img.cols - 20) {
    title_scale -= 0.05;
  }
  cv::putText(img, title, {10, 26}, kFont, title_scale, cv::Scalar(0, 0, 0), 2, cv::LINE_AA);
  // Scale bar: the longest round length within a third of the drawing.
  double bar_m = 1;
  for (double m : {1, 2, 5, 10, 20, 50, 100, 200, 500, 1000, 2000, 5000}) {
    if (m * s <= kSide / 3.0) bar_m = m;
  }
  const int bar_y = kTop + h + 2 * kMargin - 6;
  const int bar = static_cast<int>(std::lround(bar_m * s));
  cv::line(img, {kMargin, bar_y}, {kMargin + bar, bar_y}, cv::Scalar(0, 0, 0), 2);
  cv::putText(img, absl::StrCat(bar_m, " m"), {kMargin + bar + 6, bar_y + 4}, kFont, 0.4,
              cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  for (size_t k = 0; k < kStyles.size(); ++k) {
    const int x = 14, y = bar_y + 24 + static_cast<int>(k) * 18;
    cv::circle(img, {x, y - 4}, 5, kStyles[k].colour, cv::FILLED, cv::LINE_AA);
    cv::putText(img, absl::StrCat(kStyles[k].label, " (", counts[k], ")"), {x + 10, y},
                kFont, 0.38, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
  return radar::WritePng(path, img);
}

}  // namespace radarplace::eval
