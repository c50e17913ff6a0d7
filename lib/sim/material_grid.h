// The rasterised static world: a regular grid of cells (0.25 m by default), each
// holding a material and, for surfaces, the direction of the surface normal.
//
// The world is rasterised once; the sensor model then walks rays through this grid
// cell by cell, so a scan never tests individual polygons.
// Thread-compatible: drawing is single-threaded; concurrent reads are safe.
#pragma once

#include <cstdint>
#include <vector>

#include "lib/sim/geometry.h"
#include "lib/sim/material.h"

namespace radarplace::sim {

struct Cell {
  Material material = Material::kGround;
  // Surface-normal bearing modulo π, quantised to 1..255 (0 = no oriented surface).
  uint8_t normal = 0;
};

class MaterialGrid {
 public:
  MaterialGrid() = default;
  // Covers [origin.x, origin.x + rows·cell) × [origin.y, origin.y + cols·cell).
  MaterialGrid(Vec2 origin, double cell_m, int rows, int cols, Material fill);

  Vec2 origin() const { return origin_; }
  double cell_m() const { return cell_m_; }
  int rows() const { return rows_; }  // along x (north)
  int cols() const { return cols_; }  // along y (east)
  bool Inside(int r, int c) const { return r >= 0 && c >= 0 && r < rows_ && c < cols_; }
  const Cell& at(int r, int c) const { return cells_[static_cast<size_t>(r) * cols_ + c]; }
  Cell& at(int r, int c) { return cells_[static_cast<size_t>(r) * cols_ + c]; }
  const Cell* data() const { return cells_.data(); }
  // Cell containing a point (may be outside the grid).
  void CellOf(const Vec2& p, int* r, int* c) const;
  Vec2 CentreOf(int r, int c) const;
  // Material at a point; kGround outside.
  Material MaterialAt(const Vec2& p) const;

  // Quantises a normal bearing (any angle) into Cell::normal; and back (in [0, π)).
  static uint8_t QuantiseNormal(double bearing);
  static double NormalBearing(uint8_t q);

  // Drawing. `only_over`, when not kCount, restricts writes to cells of that material.
  void FillPolygon(const Polygon& poly, Material m, Material only_over = Material::kCount);
  // Every cell the segment touches (supercover), with the segment's normal stored.
  void DrawSegment(const Vec2& a, const Vec2& b, Material m, bool store_normal,
                   Material only_over = Material::kCount);
  // Cells whose centre lies within `half_width` of the polyline.
  void DrawThickPolyline(const Polyline& line, double half_width, Material m,
                         Material only_over = Material::kCount);
  void FillDisc(const Vec2& centre, double radius, Material m,
                Material only_over = Material::kCount);
  // Outline of a polygon with normals, interior filled, vertices marked `corner`.
  void DrawSolid(const Polygon& poly, Material face, Material corner);
  // True if every sample on a 1 m lattice inside `poly` is of material `free`.
  bool AreaIsFree(const Polygon& poly, Material free) const;

 private:
  void Put(int r, int c, Material m, uint8_t normal, Material only_over);

  Vec2 origin_;
  double cell_m_ = 0.25;
  int rows_ = 0;
  int cols_ = 0;
  std::vector<Cell> cells_;
};

}  // namespace radarplace::sim
