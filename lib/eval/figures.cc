#include "lib/eval/figures.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "absl/strings/str_cat.h"
#include "lib/eval/plot.h"
#include "lib/radar/png_file.h"

namespace radarplace::eval {
namespace {

constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
constexpr int kCanvas = 640;  // longest side of the matrix area, pixels
constexpr int kLeft = 80, kTop = 40, kBottom = 60, kRight = 30;

// The matrix area: rows = queries (top to bottom), cols = map scans (left to right).
struct MatrixFrame {
  int64_t nq, nm;
  int w, h;  // matrix area in pixels
  explicit MatrixFrame(int64_t q, int64_t m) : nq(std::max<int64_t>(1, q)), nm(std::max<int64_t>(1, m)) {
    const double s = double(kCanvas) / std::max(nq, nm);
    w = std::max(1, static_cast<int>(std::lround(nm * s)));
    h = std::max(1, static_cast<int>(std::lround(nq * s)));
    w = std::max(w, 80);
    h = std::max(h, 80);
  }
  int X(int64_t j) const { return static_cast<int>(j * w / nm); }
  int Y(int64_t i) const { return static_cast<int>(i * h / nq); }
  // The pixels of cell (i, j): from its corner to the next cell's, at least 1 × 1.
  cv::Rect Cell(int64_t i, int64_t j) const {
    return cv::Rect(X(j), Y(i), std::max(1, X(j + 1) - X(j)), std::max(1, Y(i + 1) - Y(i)));
  }
};

void Label(cv::Mat& img, const std::string& s, cv::Point at, double scale = 0.5, int thick = 1) {
  cv::putText(img, s, at, kFont, scale, cv::Scalar(0, 0, 0), thick, cv::LINE_AA);
}

// White page with the matrix area pasted in, titled, axes ticked in scan indices.
cv::Mat Framed(const cv::Mat& area, const MatrixFrame& f, const std::string& title) {
  cv::Mat img(kTop + f.h + kBottom, kLeft + f.w + kRight, CV_8UC3, cv::Scalar(255, 255, 255));
  area.copyTo(img(cv::Rect(kLeft, kTop, f.w, f.h)));
  cv::rectangle(img, cv::Rect(kLeft - 1, kTop - 1, f.w + 2, f.h + 2), cv::Scalar(0, 0, 0), 1);
  // A long title (large TP / FP counts on a narrow matrix) is drawn smaller, not cut off.
  double title_scale = 0.6;
  while (title_scale > 0.3 &&
         cv::getTextSize(title, kFont, title_scale, 2, nullptr).width > img.cols - 20) {
    title_scale -= 0.05;
  }
  Label(img, title, {10, 24}, title_scale, 2);
  auto ticks = [](int64_t n) {
    std::vector<int64_t> t;
    const double raw = n / 5.0;
    const double mag = std::pow(10.0, std::floor(std::log10(std::max(1.0, raw))));
    double step = mag;
    for (double m : {1.0, 2.0, 5.0, 10.0}) {
      if (raw <= m * mag) {
        step = m * mag;
        break;
      }
    }
    for (double v = 0; v < n; v += step) t.push_back(static_cast<int64_t>(v));
    return t;
  };
  for (int64_t j : ticks(f.nm)) {
    const int x = kLeft + f.X(j);
    cv::line(img, {x, kTop + f.h}, {x, kTop + f.h + 5}, cv::Scalar(0, 0, 0));
    Label(img, std::to_string(j), {x - 8, kTop + f.h + 20}, 0.4);
  }
  for (int64_t i : ticks(f.nq)) {
    const int y = kTop + f.Y(i);
    cv::line(img, {kLeft - 5, y}, {kLeft, y}, cv::Scalar(0, 0, 0));
    Label(img, std::to_string(i), {kLeft - 45, y + 4}, 0.4);
  }
  Label(img, "map scan", {kLeft + f.w / 2 - 35, kTop + f.h + 45});
  // Vertical axis name, written rotated.
  cv::Mat strip(22, 110, CV_8UC3, cv::Scalar(255, 255, 255));
  Label(strip, "query scan", {4, 16});
  cv::Mat rotated;
  cv::rotate(strip, rotated, cv::ROTATE_90_COUNTERCLOCKWISE);
  const int y0 = std::clamp(kTop + f.h / 2 - rotated.rows / 2, 0, img.rows - rotated.rows);
  rotated.copyTo(img(cv::Rect(2, y0, rotated.cols, rotated.rows)));
  return img;
}

absl::Status Write(const cv::Mat& img, const std::string& path) { return radar::WritePng(path, img); }

}  // namespace

absl::Status WriteGroundTruthFigure(const MatrixInput& input, double boundary_m,
                                    Category category, double rpt_max_heading_deg,
                                    const std::string& title, const std::string& path) {
  const int64_t nq = input.num_queries(), nm = input.num_map();
  MatrixFrame f(nq, nm);
  cv::Mat area(f.h, f.w, CV_8UC3, cv::Scalar(0, 0, 0));
  for (int64_t i = 0; i < nq; ++i) {
    for (int64_t j = 0; j < nm; ++j) {
      if (LabelPair((*input.query_poses)[i], (*input.map_poses)[j], category, boundary_m,
                    rpt_max_heading_deg) == PairLabel::kTrue) {
        cv::rectangle(area, f.Cell(i, j),
                      cv::Scalar(255, 255, 255), cv::FILLED);
      }
    }
  }
  return Write(Framed(area, f, title), path);
}

absl::Status WriteDistanceFigure(const MatrixInput& input, const std::string& title,
                                 const std::string& path) {
  const int64_t nq = input.num_queries(), nm = input.num_map();
  MatrixFrame f(nq, nm);
  // Colour scale from the 1st to the 99th percentile of the finite distances, so one
  // outlier does not wash the picture out.
  std::vector<float> finite;
  for (int64_t k = 0; k < nq * nm; ++k) {
    if (std::isfinite(input.distances[k])) finite.push_back(input.distances[k]);
  }
  float lo = 0, hi = 1;
  if (!finite.empty()) {
    std::sort(finite.begin(), finite.end());
    lo = finite[finite.size() / 100];
    hi = finite[std::min(finite.size() - 1, finite.size() * 99 / 100)];
    if (hi <= lo) hi = lo + 1e-6f;
  }
  cv::Mat grey(static_cast<int>(nq), static_cast<int>(nm), CV_32F);
  cv::Mat valid(static_cast<int>(nq), static_cast<int>(nm), CV_32F);
  for (int64_t i = 0; i < nq; ++i) {
    for (int64_t j = 0; j < nm; ++j) {
      const float d = input.distances[i * nm + j];
      const bool ok = std::isfinite(d);
      grey.at<float>(i, j) = ok ? std::clamp((d - lo) / (hi - lo), 0.0f, 1.0f) : 1.0f;
      valid.at<float>(i, j) = ok ? 1.0f : 0.0f;
    }
  }
  const int interp = (f.w < nm || f.h < nq) ? cv::INTER_AREA : cv::INTER_NEAREST;
  cv::Mat g, v;
  cv::resize(grey, g, cv::Size(f.w, f.h), 0, 0, interp);
  cv::resize(valid, v, cv::Size(f.w, f.h), 0, 0, interp);
  cv::Mat g8;
  g.convertTo(g8, CV_8U, 255.0);
  cv::Mat colour;
  cv::applyColorMap(g8, colour, cv::COLORMAP_VIRIDIS);
  for (int y = 0; y < f.h; ++y) {
    for (int x = 0; x < f.w; ++x) {
      if (v.at<float>(y, x) < 0.5f) colour.at<cv::Vec3b>(y, x) = cv::Vec3b(0, 0, 0);
    }
  }
  char range[96];
  std::snprintf(range, sizeof range, "  [%.3g (dark) .. %.3g (light)]", lo, hi);
  return Write(Framed(colour, f, title + range), path);
}

std::vector<MatchPair> MatchesAtThreshold(const MatrixInput& input, float threshold) {
  std::vector<MatchPair> out;
  const int64_t nq = input.num_queries(), nm = input.num_map();
  for (int64_t i = 0; i < nq; ++i) {
    for (int64_t j = 0; j < nm; ++j) {
      if (input.distances[i * nm + j] <= threshold) out.push_back({i, j});
    }
  }
  return out;
}

std::vector<MatchPair> MatchesTopN(const MatrixInput& input, int n) {
  std::vector<MatchPair> out;
  const auto top = TopMatches(input, n);
  for (size_t i = 0; i < top.size(); ++i) {
    for (int64_t j : top[i]) out.push_back({static_cast<int64_t>(i), j});
  }
  return out;
}

absl::Status WriteMatchFigure(const MatrixInput& input, const std::vector<MatchPair>& matches,
                              double boundary_m, const std::string& title,
                              const std::string& path) {
  MatrixFrame f(input.num_queries(), input.num_map());
  cv::Mat area(f.h, f.w, CV_8UC3, cv::Scalar(0, 0, 0));
  int64_t tp = 0, fp = 0;
  // False positives first, so a pixel holding both shows the true positive on top.
  for (int pass = 0; pass < 2; ++pass) {
    for (const MatchPair& m : matches) {
      const bool t = LabelPair((*input.query_poses)[m.query], (*input.map_poses)[m.map],
                               Category::kAll, boundary_m, 90) == PairLabel::kTrue;
      if (t != (pass == 1)) continue;
      (t ? tp : fp)++;
      cv::rectangle(area, f.Cell(m.query, m.map),
                    t ? cv::Scalar(0, 200, 0) : cv::Scalar(0, 0, 230), cv::FILLED);
    }
  }
  return Write(Framed(area, f, absl::StrCat(title, "  (TP ", tp, " green, FP ", fp, " red)")),
               path);
}

absl::Status WritePrFigure(const std::vector<NamedPr>& curves, const std::string& title,
                           const std::string& path) {
  LineChart chart;
  chart.title = title;
  chart.x_label = "recall";
  chart.y_label = "precision";
  for (const NamedPr& c : curves) {
    if (c.pr == nullptr) continue;
    LineSeries s;
    char name[128];
    std::snprintf(name, sizeof name, "%s AUC %.2f", c.name.c_str(), c.pr->auc);
    s.name = name;
    s.x.push_back(0);
    s.y.push_back(1);  // the (R=0, P=1) end point the AUC includes
    for (const PrPoint& p : c.pr->curve) {
      s.x.push_back(p.recall);
      s.y.push_back(p.precision);
    }
    chart.series.push_back(std::move(s));
  }
  return WriteLineChart(chart, path);
}

absl::Status WriteRecallAtNFigure(const std::vector<NamedRecallAtN>& curves,
                                  const std::string& title, const std::string& path) {
  LineChart chart;
  chart.title = title;
  chart.x_label = "N (map candidates)";
  chart.y_label = "Recall@N (%)";
  chart.markers = true;
  chart.x_min = 1;
  chart.y_min = 0;
  chart.y_max = 100;
  for (const NamedRecallAtN& c : curves) {
    if (c.recall == nullptr) continue;
    LineSeries s;
    s.name = c.name;
    for (size_t n = 0; n < c.recall->recall.size(); ++n) {
      s.x.push_back(double(n + 1));
      s.y.push_back(100 * c.recall->recall[n]);
    }
    chart.x_max = std::max(chart.x_max, double(c.recall->recall.size()));
    chart.series.push_back(std::move(s));
  }
  return WriteLineChart(chart, path);
}

}  // namespace radarplace::eval
