#include "lib/sim/world_image.h"

#include <algorithm>
#include <cmath>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "absl/strings/str_cat.h"
#include "lib/radar/png_file.h"

namespace radarplace::sim {
namespace {

// Which material shows when several share a pixel (obstacles over ground).
int Priority(Material m) {
  switch (m) {
    case Material::kBuildingCorner: return 9;
    case Material::kBuilding: return 8;
    case Material::kWall: return 7;
    case Material::kTrunk: return 6;
    case Material::kFence: return 5;
    case Material::kHedge: return 4;
    case Material::kFoliage: return 3;
    case Material::kKerb: return 2;
    default: return 1;
  }
}

cv::Vec3b Colour(Material m) {  // BGR
  switch (m) {
    case Material::kGround: return {150, 170, 180};
    case Material::kAsphalt: return {70, 70, 70};
    case Material::kPavement: return {160, 160, 160};
    case Material::kGrass: return {90, 160, 100};
    case Material::kKerb: return {210, 210, 210};
    case Material::kBuilding: return {60, 80, 150};
    case Material::kBuildingCorner: return {30, 40, 110};
    case Material::kWall: return {40, 110, 200};
    case Material::kFence: return {170, 90, 160};
    case Material::kHedge: return {30, 100, 30};
    case Material::kFoliage: return {50, 140, 50};
    case Material::kTrunk: return {30, 60, 90};
    default: return {255, 0, 255};
  }
}

}  // namespace

absl::Status WriteWorldImage(const std::string& path, const City& city, const std::vector<ForayPlan>& plans,
                             double metres_per_pixel) {
  const MaterialGrid& grid = city.grid();
  const int step = std::max(1, static_cast<int>(std::round(metres_per_pixel / grid.cell_m())));
  const int h = grid.rows() / step, w = grid.cols() / step;
  if (h < 1 || w < 1) return absl::InvalidArgumentError(absl::StrCat("world too small for an image: ", path));
  cv::Mat img(h, w, CV_8UC3);
  for (int i = 0; i < h; ++i) {
    for (int j = 0; j < w; ++j) {
      Material best = Material::kGround;
      int best_p = -1;
      for (int di = 0; di < step; ++di) {
        for (int dj = 0; dj < step; ++dj) {
          const Material m = grid.at(i * step + di, j * step + dj).material;
          if (Priority(m) > best_p) {
            best_p = Priority(m);
            best = m;
          }
        }
      }
      img.at<cv::Vec3b>(h - 1 - i, j) = Colour(best);  // north up
    }
  }
  const double px_per_m = 1.0 / (step * grid.cell_m());
  auto to_px = [&](const Vec2& p) {
    return cv::Point(static_cast<int>(std::lround((p.y - grid.origin().y) * px_per_m)),
                     h - 1 - static_cast<int>(std::lround((p.x - grid.origin().x) * px_per_m)));
  };
  for (const auto& p : city.points()) cv::circle(img, to_px(p.position), 1, cv::Scalar(255, 255, 255), -1);
  const cv::Scalar palette[] = {{255, 200, 0}, {0, 200, 255}, {255, 0, 200}, {0, 255, 120},
                                {200, 120, 255}, {255, 255, 0}, {120, 255, 255}, {255, 120, 120}};
  for (size_t k = 0; k < plans.size(); ++k) {
    const auto& poses = plans[k].drive.poses();
    cv::Scalar colour = plans[k].role == "map" ? cv::Scalar(0, 0, 255)
                        : plans[k].role == "query" ? cv::Scalar(255, 60, 0)
                                                   : palette[k % 8];
    std::vector<cv::Point> pts;
    for (size_t i = 0; i < poses.size(); i += 10) pts.push_back(to_px(poses[i].position));
    const int thickness = plans[k].role == "train" ? 1 : 2;
    cv::polylines(img, pts, false, colour, thickness, cv::LINE_AA);
    if (!pts.empty()) {
      cv::circle(img, pts.front(), 4, colour, -1);
      cv::putText(img, plans[k].name, pts.front() + cv::Point(6, -6), cv::FONT_HERSHEY_SIMPLEX, 0.5, colour, 1,
                  cv::LINE_AA);
    }
  }
  return radar::WritePng(path, img);
}

}  // namespace radarplace::sim
