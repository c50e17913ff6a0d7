#include "lib/eval/plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "absl/strings/str_cat.h"
#include "lib/radar/png_file.h"

namespace radarplace::eval {
namespace {

constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
const cv::Scalar kBlack(0, 0, 0), kGrey(200, 200, 200), kWhite(255, 255, 255);

// Distinct colours (BGR), in the order series are drawn.
cv::Scalar Palette(size_t i) {
  static const cv::Scalar colours[] = {
      {180, 119, 31}, {14, 127, 255}, {44, 160, 44}, {40, 39, 214},
      {189, 103, 148}, {75, 86, 140}, {194, 119, 227}, {127, 127, 127}};
  return colours[i % (sizeof(colours) / sizeof(colours[0]))];
}

void Text(cv::Mat& img, const std::string& s, cv::Point at, double scale = 0.5,
          cv::Scalar colour = kBlack, int thickness = 1) {
  cv::putText(img, s, at, kFont, scale, colour, thickness, cv::LINE_AA);
}

cv::Size TextSize(const std::string& s, double scale = 0.5, int thickness = 1) {
  int base = 0;
  return cv::getTextSize(s, kFont, scale, thickness, &base);
}

void CentredText(cv::Mat& img, const std::string& s, cv::Point centre, double scale = 0.5,
                 int thickness = 1) {
  const cv::Size sz = TextSize(s, scale, thickness);
  Text(img, s, {centre.x - sz.width / 2, centre.y + sz.height / 2}, scale, kBlack, thickness);
}

// Vertical text reading bottom-to-top, centred on `centre`.
void VerticalText(cv::Mat& img, const std::string& s, cv::Point centre, double scale = 0.5) {
  const cv::Size sz = TextSize(s, scale);
  cv::Mat strip(sz.height + 8, sz.width + 4, CV_8UC3, kWhite);
  Text(strip, s, {2, sz.height + 2}, scale);
  cv::Mat rotated;
  cv::rotate(strip, rotated, cv::ROTATE_90_COUNTERCLOCKWISE);
  const int x = std::clamp(centre.x - rotated.cols / 2, 0, img.cols - rotated.cols);
  const int y = std::clamp(centre.y - rotated.rows / 2, 0, img.rows - rotated.rows);
  rotated.copyTo(img(cv::Rect(x, y, rotated.cols, rotated.rows)));
}

std::string Tick(double v) {
  char buf[32];
  if (std::abs(v) >= 100 || v == std::round(v)) std::snprintf(buf, sizeof buf, "%.0f", v);
  else if (std::abs(v) >= 1) std::snprintf(buf, sizeof buf, "%.1f", v);
  else std::snprintf(buf, sizeof buf, "%.2f", v);
  return buf;
}

// A "nice" tick step giving about `n` ticks over span.
double NiceStep(double span, int n) {
  const double raw = span / std::max(1, n);
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 2.5, 5.0, 10.0}) {
    if (raw <= m * mag) return m * mag;
  }
  return 10 * mag;
}

struct Frame {
  cv::Rect area;  // the plotting area in pixels
  double x0, x1, y0, y1;
  cv::Point Map(double x, double y) const {
    const double fx = (x - x0) / (x1 - x0), fy = (y - y0) / (y1 - y0);
    return {area.x + static_cast<int>(std::lround(fx * area.width)),
            area.y + area.height - static_cast<int>(std::lround(fy * area.height))};
  }
};

// Axes, grid, ticks, title and labels. `x_ticks` false leaves the x axis to the caller.
void DrawAxes(cv::Mat& img, const Frame& f, const std::string& title, const std::string& xl,
              const std::string& yl, bool x_ticks) {
  const double ys = NiceStep(f.y1 - f.y0, 5);
  for (double y = std::ceil(f.y0 / ys) * ys; y <= f.y1 + 1e-9; y += ys) {
    const cv::Point p = f.Map(f.x0, y);
    cv::line(img, p, {f.area.x + f.area.width, p.y}, kGrey, 1);
    const std::string t = Tick(y);
    Text(img, t, {p.x - TextSize(t).width - 8, p.y + 5});
  }
  if (x_ticks) {
    const double xs = NiceStep(f.x1 - f.x0, 8);
    for (double x = std::ceil(f.x0 / xs) * xs; x <= f.x1 + 1e-9; x += xs) {
      const cv::Point p = f.Map(x, f.y0);
      cv::line(img, p, {p.x, f.area.y}, kGrey, 1);
      CentredText(img, Tick(x), {p.x, p.y + 16});
    }
  }
  cv::rectangle(img, f.area, kBlack, 1);
  CentredText(img, title, {f.area.x + f.area.width / 2, 22}, 0.65, 2);
  CentredText(img, xl, {f.area.x + f.area.width / 2, f.area.y + f.area.height + 42});
  VerticalText(img, yl, {22, f.area.y + f.area.height / 2});
}

void DrawLegend(cv::Mat& img, const std::vector<std::string>& names, int x, int y, bool bars) {
  for (size_t i = 0; i < names.size(); ++i) {
    const int yy = y + static_cast<int>(i) * 22;
    if (bars) cv::rectangle(img, {x, yy - 6}, {x + 24, yy + 6}, Palette(i), cv::FILLED);
    else cv::line(img, {x, yy}, {x + 24, yy}, Palette(i), 3, cv::LINE_AA);
    Text(img, names[i], {x + 32, yy + 5});
  }
}

absl::Status Write(const cv::Mat& img, const std::string& path) { return radar::WritePng(path, img); }

}  // namespace

absl::Status WriteLineChart(const LineChart& chart, const std::string& path, int width,
                            int height) {
  cv::Mat img(height, width, CV_8UC3, kWhite);
  Frame f{cv::Rect(80, 40, width - 80 - 200, height - 40 - 65), chart.x_min,
          chart.x_max > chart.x_min ? chart.x_max : chart.x_min + 1, chart.y_min,
          chart.y_max > chart.y_min ? chart.y_max : chart.y_min + 1};
  DrawAxes(img, f, chart.title, chart.x_label, chart.y_label, true);
  cv::Mat plot = img(f.area);
  std::vector<std::string> names;
  for (size_t s = 0; s < chart.series.size(); ++s) {
    const LineSeries& ls = chart.series[s];
    names.push_back(ls.name);
    std::vector<cv::Point> pts;
    for (size_t i = 0; i < std::min(ls.x.size(), ls.y.size()); ++i) {
      const cv::Point p = f.Map(ls.x[i], ls.y[i]);
      pts.push_back(p - f.area.tl());  // drawn inside the clipped plot area
    }
    if (pts.size() >= 2) cv::polylines(plot, pts, false, Palette(s), 2, cv::LINE_AA);
    if (chart.markers || pts.size() == 1) {
      for (const cv::Point& p : pts) cv::circle(plot, p, 3, Palette(s), cv::FILLED, cv::LINE_AA);
    }
  }
  DrawLegend(img, names, f.area.x + f.area.width + 16, f.area.y + 12, false);
  return Write(img, path);
}

absl::Status WriteBarChart(const BarChart& chart, const std::string& path, int width,
                           int height) {
  cv::Mat img(height, width, CV_8UC3, kWhite);
  const double y_max = chart.y_max > 0 ? chart.y_max : 1;
  Frame f{cv::Rect(80, 40, width - 80 - 200, height - 40 - 65), 0, 1, 0, y_max};
  DrawAxes(img, f, chart.title, "", chart.y_label, false);
  const size_t groups = chart.groups.size(), series = chart.series.size();
  const double group_w = groups ? double(f.area.width) / groups : f.area.width;
  const double bar_w = series ? group_w * 0.8 / series : group_w;
  for (size_t g = 0; g < groups; ++g) {
    const double gx = f.area.x + g * group_w + group_w * 0.1;
    for (size_t s = 0; s < series; ++s) {
      const double v = (s < chart.values.size() && g < chart.values[s].size()) ? chart.values[s][g] : 0;
      const cv::Point top = f.Map(0, std::clamp(v, 0.0, y_max));
      const int x0 = static_cast<int>(gx + s * bar_w), x1 = static_cast<int>(gx + (s + 1) * bar_w) - 2;
      cv::rectangle(img, {x0, top.y}, {x1, f.area.y + f.area.height}, Palette(s), cv::FILLED);
      if (bar_w >= 26) {
        const std::string t = Tick(v);
        const cv::Size sz = TextSize(t, 0.4);
        Text(img, t, {(x0 + x1) / 2 - sz.width / 2, std::max(f.area.y + 12, top.y - 4)}, 0.4);
      }
    }
    CentredText(img, chart.groups[g], {static_cast<int>(f.area.x + (g + 0.5) * group_w),
                                       f.area.y + f.area.height + 16});
  }
  DrawLegend(img, chart.series, f.area.x + f.area.width + 16, f.area.y + 12, true);
  return Write(img, path);
}

}  // namespace radarplace::eval
