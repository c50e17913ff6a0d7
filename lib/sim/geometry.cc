#include "lib/sim/geometry.h"

#include <algorithm>

namespace radarplace::sim {

std::vector<double> ArcLengths(const Polyline& line) {
  std::vector<double> arc(line.size(), 0.0);
  for (size_t i = 1; i < line.size(); ++i) arc[i] = arc[i - 1] + (line[i] - line[i - 1]).Norm();
  return arc;
}

Vec2 PointAt(const Polyline& line, const std::vector<double>& arc, double s, Vec2* tangent) {
  if (line.size() == 1) {
    if (tangent) *tangent = {1, 0};
    return line[0];
  }
  s = std::clamp(s, 0.0, arc.back());
  size_t i = std::upper_bound(arc.begin(), arc.end(), s) - arc.begin();
  i = std::clamp<size_t>(i, 1, line.size() - 1);
  const double len = arc[i] - arc[i - 1];
  const double f = len > 0 ? (s - arc[i - 1]) / len : 0.0;
  if (tangent) *tangent = (line[i] - line[i - 1]).Normalized();
  return line[i - 1] + (line[i] - line[i - 1]) * f;
}

Polyline Resample(const Polyline& line, double step) {
  if (line.size() < 2) return line;
  const auto arc = ArcLengths(line);
  const int n = std::max(1, static_cast<int>(std::ceil(arc.back() / step)));
  Polyline out;
  out.reserve(n + 1);
  for (int k = 0; k <= n; ++k) out.push_back(PointAt(line, arc, arc.back() * k / n, nullptr));
  return out;
}

Polyline SmoothCorners(const Polyline& line, int iterations) {
  Polyline cur = line;
  for (int it = 0; it < iterations && cur.size() > 2; ++it) {
    Polyline next;
    next.reserve(cur.size() * 2);
    next.push_back(cur.front());
    for (size_t i = 0; i + 1 < cur.size(); ++i) {
      next.push_back(cur[i] * 0.75 + cur[i + 1] * 0.25);
      next.push_back(cur[i] * 0.25 + cur[i + 1] * 0.75);
    }
    next.push_back(cur.back());
    cur.swap(next);
  }
  return cur;
}

bool PointInPolygon(const Polygon& poly, const Vec2& p) {
  bool inside = false;
  for (size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    const Vec2& a = poly[i];
    const Vec2& b = poly[j];
    if ((a.y > p.y) != (b.y > p.y) && p.x < (b.x - a.x) * (p.y - a.y) / (b.y - a.y) + a.x) {
      inside = !inside;
    }
  }
  return inside;
}

}  // namespace radarplace::sim
