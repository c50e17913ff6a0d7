// 2-D vectors and polylines in the simulator's local metric frame:
// x = north, y = east (metres), angles are bearings from north towards east,
// matching the Oxford INS convention (northing, easting, yaw).
#pragma once

#include <cmath>
#include <vector>

namespace radarplace::sim {

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kTwoPi = 2.0 * kPi;

struct Vec2 {
  double x = 0;  // north
  double y = 0;  // east
  Vec2 operator+(const Vec2& o) const { return {x + o.x, y + o.y}; }
  Vec2 operator-(const Vec2& o) const { return {x - o.x, y - o.y}; }
  Vec2 operator*(double s) const { return {x * s, y * s}; }
  double Dot(const Vec2& o) const { return x * o.x + y * o.y; }
  double Cross(const Vec2& o) const { return x * o.y - y * o.x; }
  double Norm() const { return std::hypot(x, y); }
  Vec2 Normalized() const {
    const double n = Norm();
    return n > 0 ? Vec2{x / n, y / n} : Vec2{1, 0};
  }
};

// Unit vector of a bearing (0 = north, π/2 = east).
inline Vec2 Direction(double bearing) { return {std::cos(bearing), std::sin(bearing)}; }
inline double Bearing(const Vec2& v) { return std::atan2(v.y, v.x); }
// For a direction of travel d, the unit vector to the driver's left / right.
inline Vec2 LeftOf(const Vec2& d) { return {d.y, -d.x}; }
inline Vec2 RightOf(const Vec2& d) { return {-d.y, d.x}; }
// Wraps into (-π, π].
inline double Wrap(double a) {
  a = std::fmod(a + kPi, kTwoPi);
  if (a <= 0) a += kTwoPi;
  return a - kPi;
}

using Polyline = std::vector<Vec2>;
using Polygon = std::vector<Vec2>;  // closed implicitly, either winding

// Cumulative arc length at each vertex (first 0).
std::vector<double> ArcLengths(const Polyline& line);
// Point and unit tangent at arc length s (clamped to the ends).
Vec2 PointAt(const Polyline& line, const std::vector<double>& arc, double s, Vec2* tangent);
// Resamples at (about) `step` metres, keeping both ends.
Polyline Resample(const Polyline& line, double step);
// Chaikin corner cutting, `iterations` times; keeps the end points.
Polyline SmoothCorners(const Polyline& line, int iterations);
bool PointInPolygon(const Polygon& poly, const Vec2& p);

}  // namespace radarplace::sim
