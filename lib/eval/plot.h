// Minimal charts drawn with OpenCV (no plotting library on these machines): line
// charts with axes, ticks, labels and a legend, and grouped bar charts. Enough for the
// paper's PR curves, Recall@N curves and ablation bars.
//
// Thread-compatible: a chart is built and written by one thread.
#pragma once

#include <string>
#include <vector>

#include "absl/status/status.h"

namespace radarplace::eval {

struct LineSeries {
  std::string name;
  std::vector<double> x;
  std::vector<double> y;
};

struct LineChart {
  std::string title;
  std::string x_label;
  std::string y_label;
  double x_min = 0, x_max = 1, y_min = 0, y_max = 1;
  std::vector<LineSeries> series;
  bool markers = false;  // draw a dot at every point (short series, e.g. Recall@N)
};

struct BarChart {
  std::string title;
  std::string y_label;
  std::vector<std::string> groups;  // x-axis groups (e.g. metrics)
  std::vector<std::string> series;  // bars within a group (e.g. strategies), in legend
  std::vector<std::vector<double>> values;  // values[series][group]
  double y_max = 1;  // y axis from 0 to y_max
};

// Write the chart as a PNG (width × height pixels). Errors name the path.
absl::Status WriteLineChart(const LineChart& chart, const std::string& path, int width = 900,
                            int height = 600);
absl::Status WriteBarChart(const BarChart& chart, const std::string& path, int width = 1000,
                           int height = 600);

}  // namespace radarplace::eval
