#include "lib/sim/material_grid.h"

#include <algorithm>
#include <cmath>

namespace radarplace::sim {

MaterialGrid::MaterialGrid(Vec2 origin, double cell_m, int rows, int cols, Material fill)
    : origin_(origin), cell_m_(cell_m), rows_(rows), cols_(cols),
      cells_(static_cast<size_t>(rows) * cols, Cell{fill, 0}) {}

void MaterialGrid::CellOf(const Vec2& p, int* r, int* c) const {
  *r = static_cast<int>(std::floor((p.x - origin_.x) / cell_m_));
  *c = static_cast<int>(std::floor((p.y - origin_.y) / cell_m_));
}

Vec2 MaterialGrid::CentreOf(int r, int c) const {
  return {origin_.x + (r + 0.5) * cell_m_, origin_.y + (c + 0.5) * cell_m_};
}

Material MaterialGrid::MaterialAt(const Vec2& p) const {
  int r, c;
  CellOf(p, &r, &c);
  return Inside(r, c) ? at(r, c).material : Material::kGround;
}

uint8_t MaterialGrid::QuantiseNormal(double bearing) {
  double a = std::fmod(bearing, kPi);
  if (a < 0) a += kPi;
  return static_cast<uint8_t>(1 + std::min(254, static_cast<int>(a / kPi * 255.0)));
}

double MaterialGrid::NormalBearing(uint8_t q) { return (q - 1 + 0.5) / 255.0 * kPi; }

void MaterialGrid::Put(int r, int c, Material m, uint8_t normal, Material only_over) {
  if (!Inside(r, c)) return;
  Cell& cell = at(r, c);
  if (only_over != Material::kCount && cell.material != only_over) return;
  cell.material = m;
  cell.normal = normal;
}

void MaterialGrid::FillPolygon(const Polygon& poly, Material m, Material only_over) {
  if (poly.size() < 3) return;
  double x0 = poly[0].x, x1 = poly[0].x;
  for (const auto& p : poly) {
    x0 = std::min(x0, p.x);
    x1 = std::max(x1, p.x);
  }
  int r0, r1, dummy;
  CellOf({x0, origin_.y}, &r0, &dummy);
  CellOf({x1, origin_.y}, &r1, &dummy);
  r0 = std::max(r0, 0);
  r1 = std::min(r1, rows_ - 1);
  std::vector<double> crossings;
  for (int r = r0; r <= r1; ++r) {
    const double x = origin_.x + (r + 0.5) * cell_m_;
    crossings.clear();
    for (size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
      const Vec2& a = poly[i];
      const Vec2& b = poly[j];
      if ((a.x > x) != (b.x > x)) crossings.push_back(a.y + (x - a.x) * (b.y - a.y) / (b.x - a.x));
    }
    std::sort(crossings.begin(), crossings.end());
    for (size_t k = 0; k + 1 < crossings.size(); k += 2) {
      const int c0 = std::max(0, static_cast<int>(std::ceil((crossings[k] - origin_.y) / cell_m_ - 0.5)));
      const int c1 = std::min(cols_ - 1,
                              static_cast<int>(std::floor((crossings[k + 1] - origin_.y) / cell_m_ - 0.5)));
      for (int c = c0; c <= c1; ++c) Put(r, c, m, 0, only_over);
    }
  }
}

void MaterialGrid::DrawSegment(const Vec2& a, const Vec2& b, Material m, bool store_normal,
                               Material only_over) {
  const Vec2 d = b - a;
  const uint8_t normal = store_normal ? QuantiseNormal(Bearing(d) + kPi / 2) : 0;
  // Amanatides–Woo traversal visits every cell the segment crosses.
  const double ax = (a.x - origin_.x) / cell_m_, ay = (a.y - origin_.y) / cell_m_;
  const double bx = (b.x - origin_.x) / cell_m_, by = (b.y - origin_.y) / cell_m_;
  int r = static_cast<int>(std::floor(ax)), c = static_cast<int>(std::floor(ay));
  const int r_end = static_cast<int>(std::floor(bx)), c_end = static_cast<int>(std::floor(by));
  const double dx = bx - ax, dy = by - ay;
  const int sr = dx > 0 ? 1 : -1, sc = dy > 0 ? 1 : -1;
  const double tdx = dx != 0 ? std::abs(1.0 / dx) : 1e30;
  const double tdy = dy != 0 ? std::abs(1.0 / dy) : 1e30;
  double tmx = dx != 0 ? ((dx > 0 ? (r + 1 - ax) : (ax - r)) * tdx) : 1e30;
  double tmy = dy != 0 ? ((dy > 0 ? (c + 1 - ay) : (ay - c)) * tdy) : 1e30;
  const int max_steps = std::abs(r_end - r) + std::abs(c_end - c) + 2;
  for (int step = 0; step < max_steps; ++step) {
    Put(r, c, m, normal, only_over);
    if (r == r_end && c == c_end) break;
    if (tmx < tmy) {
      r += sr;
      tmx += tdx;
    } else {
      c += sc;
      tmy += tdy;
    }
  }
}

void MaterialGrid::DrawThickPolyline(const Polyline& line, double half_width, Material m,
                                     Material only_over) {
  for (size_t i = 0; i + 1 < line.size(); ++i) {
    const Vec2 a = line[i], b = line[i + 1];
    const Vec2 d = b - a;
    const double len2 = std::max(1e-12, d.Dot(d));
    const double lo_x = std::min(a.x, b.x) - half_width, hi_x = std::max(a.x, b.x) + half_width;
    const double lo_y = std::min(a.y, b.y) - half_width, hi_y = std::max(a.y, b.y) + half_width;
    int r0, c0, r1, c1;
    CellOf({lo_x, lo_y}, &r0, &c0);
    CellOf({hi_x, hi_y}, &r1, &c1);
    r0 = std::max(r0, 0);
    c0 = std::max(c0, 0);
    r1 = std::min(r1, rows_ - 1);
    c1 = std::min(c1, cols_ - 1);
    const double hw2 = half_width * half_width;
    for (int r = r0; r <= r1; ++r) {
      for (int c = c0; c <= c1; ++c) {
        const Vec2 p = CentreOf(r, c);
        const double t = std::clamp((p - a).Dot(d) / len2, 0.0, 1.0);
        const Vec2 q = a + d * t - p;
        if (q.Dot(q) <= hw2) Put(r, c, m, 0, only_over);
      }
    }
  }
}

void MaterialGrid::FillDisc(const Vec2& centre, double radius, Material m, Material only_over) {
  int r0, c0, r1, c1;
  CellOf({centre.x - radius, centre.y - radius}, &r0, &c0);
  CellOf({centre.x + radius, centre.y + radius}, &r1, &c1);
  for (int r = std::max(r0, 0); r <= std::min(r1, rows_ - 1); ++r) {
    for (int c = std::max(c0, 0); c <= std::min(c1, cols_ - 1); ++c) {
      const Vec2 q = CentreOf(r, c) - centre;
      if (q.Dot(q) <= radius * radius) Put(r, c, m, 0, only_over);
    }
  }
}

void MaterialGrid::DrawSolid(const Polygon& poly, Material face, Material corner) {
  FillPolygon(poly, face);
  for (size_t i = 0; i < poly.size(); ++i) {
    DrawSegment(poly[i], poly[(i + 1) % poly.size()], face, /*store_normal=*/true);
  }
  for (const auto& v : poly) {
    int r, c;
    CellOf(v, &r, &c);
    Put(r, c, corner, 0, Material::kCount);
  }
}

bool MaterialGrid::AreaIsFree(const Polygon& poly, Material free) const {
  double x0 = 1e30, x1 = -1e30, y0 = 1e30, y1 = -1e30;
  for (const auto& p : poly) {
    x0 = std::min(x0, p.x);
    x1 = std::max(x1, p.x);
    y0 = std::min(y0, p.y);
    y1 = std::max(y1, p.y);
  }
  for (double x = x0; x <= x1 + 1e-9; x += 1.0) {
    for (double y = y0; y <= y1 + 1e-9; y += 1.0) {
      const Vec2 p{std::min(x, x1), std::min(y, y1)};
      if (!PointInPolygon(poly, p)) continue;
      int r, c;
      CellOf(p, &r, &c);
      if (!Inside(r, c) || at(r, c).material != free) return false;
    }
  }
  // Vertices too, so thin shapes are checked at their ends.
  for (const auto& p : poly) {
    int r, c;
    CellOf(p, &r, &c);
    if (!Inside(r, c) || at(r, c).material != free) return false;
  }
  return true;
}

}  // namespace radarplace::sim
