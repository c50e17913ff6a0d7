#include "lib/sim/city.h"

#include <algorithm>
#include <cmath>

#include "lib/sim/random.h"

namespace radarplace::sim {
namespace {

constexpr double kPavementM = 3.0;

// Building footprints in a street frame: u along the road, v away from it,
// (0, 0) the front-left corner. A handful shared by the whole city.
struct Template {
  double width;
  Polygon shape;
};

std::vector<Template> MakeTemplates() {
  std::vector<Template> t;
  t.push_back({6.0, {{0, 0}, {6, 0}, {6, 9}, {0, 9}}});                       // terrace house
  t.push_back({5.5, {{0, 0}, {5.5, 0}, {5.5, 8}, {3, 8}, {3, 12}, {0, 12}}});  // terrace + extension
  t.push_back({9.0, {{0, 1.2}, {2.5, 1.2}, {2.5, 0}, {6, 0}, {6, 1.2}, {9, 1.2}, {9, 10}, {0, 10}}});  // bay front
  t.push_back({11.0, {{0, 0}, {11, 0}, {11, 7}, {5, 7}, {5, 13}, {0, 13}}});  // L-shaped detached
  t.push_back({9.0, {{0, 0}, {9, 0}, {9, 9}, {0, 9}}});                       // square detached
  t.push_back({20.0, {{0, 0}, {20, 0}, {20, 14}, {0, 14}}});                  // flats
  t.push_back({32.0, {{0, 0}, {32, 0}, {32, 22}, {18, 22}, {18, 16}, {0, 16}}});  // commercial
  return t;
}

enum class Side { kTerrace, kDetached, kCommercial, kPark, kWall, kOpen };

}  // namespace

class CityBuilder {
 public:
  CityBuilder(const CityConfig& config, uint64_t seed, City* city)
      : config_(config), rng_(DeriveSeed(seed, 0xC17)), city_(city), templates_(MakeTemplates()) {}

  void Build() {
    const double extent = config_.roads.extent_m;
    const int cells = static_cast<int>(std::ceil(extent / config_.cell_m));
    city_->extent_m_ = extent;
    city_->grid_ = MaterialGrid({0, 0}, config_.cell_m, cells, cells, Material::kGround);
    city_->roads_ = RoadNetwork::Generate(config_.roads, city_->seed_);
    DrawRoads();
    const auto& edges = city_->roads_.edges();
    for (size_t e = 0; e < edges.size(); ++e) {
      for (int side : {-1, 1}) LineStreetSide(static_cast<int>(e), side);
    }
    for (size_t e = 0; e < edges.size(); ++e) StreetFurniture(static_cast<int>(e));
    BackLand();
    city_->BuildIndex();
  }

 private:
  MaterialGrid& grid() { return city_->grid_; }

  // Offset copy of a centreline, `d` metres to the right of its direction.
  static Polyline Offset(const Polyline& line, double d) {
    Polyline out(line.size());
    for (size_t i = 0; i < line.size(); ++i) {
      const Vec2 t = (line[std::min(i + 1, line.size() - 1)] - line[i > 0 ? i - 1 : 0]).Normalized();
      out[i] = line[i] + RightOf(t) * d;
    }
    return out;
  }

  void DrawRoads() {
    const auto& net = city_->roads_;
    for (const auto& e : net.edges()) grid().DrawThickPolyline(e.centreline, e.half_width + kPavementM, Material::kPavement);
    for (const auto& n : net.nodes()) {
      if (n.edges.empty()) continue;
      const double r = n.roundabout_radius > 0 ? n.roundabout_radius + 8 : 9;
      grid().FillDisc(n.position, r, Material::kPavement);
    }
    for (const auto& e : net.edges()) grid().DrawThickPolyline(e.centreline, e.half_width, Material::kAsphalt);
    for (const auto& n : net.nodes()) {
      if (n.edges.empty()) continue;
      if (n.roundabout_radius > 0) {
        grid().FillDisc(n.position, n.roundabout_radius + 4.5, Material::kAsphalt);
        grid().FillDisc(n.position, n.roundabout_radius - 4.0, Material::kGrass);
        // Island kerb, a sign post and a small tree or bollards on the island.
        Polyline ring;
        for (int k = 0; k <= 48; ++k) ring.push_back(n.position + Direction(kTwoPi * k / 48) * (n.roundabout_radius - 4.0));
        for (size_t k = 0; k + 1 < ring.size(); ++k) grid().DrawSegment(ring[k], ring[k + 1], Material::kKerb, false);
        if (rng_.Bernoulli(0.5)) Tree(n.position, rng_.Uniform(2.5, 4.0), 0.7);
        city_->points_.push_back({n.position + Direction(rng_.Uniform(0, kTwoPi)) * 3.0, 1.5});
      } else {
        grid().FillDisc(n.position, 7.5, Material::kAsphalt, Material::kPavement);
      }
    }
    // Kerb lines where the carriageway meets the pavement.
    for (const auto& e : net.edges()) {
      for (double side : {-1.0, 1.0}) {
        const Polyline k = Offset(e.centreline, side * (e.half_width + 0.12));
        for (size_t i = 0; i + 1 < k.size(); ++i) grid().DrawSegment(k[i], k[i + 1], Material::kKerb, false, Material::kPavement);
      }
    }
  }

  void Tree(const Vec2& c, double radius, double density) {
    auto& g = grid();
    int r0, c0, r1, c1;
    g.CellOf(c - Vec2{radius, radius}, &r0, &c0);
    g.CellOf(c + Vec2{radius, radius}, &r1, &c1);
    for (int r = r0; r <= r1; ++r) {
      for (int cc = c0; cc <= c1; ++cc) {
        if (!g.Inside(r, cc)) continue;
        const double d = (g.CentreOf(r, cc) - c).Norm() / radius;
        if (d > 1) continue;
        const Material m = g.at(r, cc).material;
        if (m != Material::kGround && m != Material::kGrass && m != Material::kPavement) continue;
        // Denser towards the middle: a clump of leaves, not a disc.
        if (CellHash01(city_->seed_ ^ 0x7EE, r, cc) < density * (1.0 - 0.6 * d * d)) {
          g.at(r, cc) = Cell{Material::kFoliage, 0};
        }
      }
    }
    g.FillDisc(c, 0.22, Material::kTrunk);
    city_->points_.push_back({c, 0.6});
  }

  void Hedge(const Polyline& line) {
    for (size_t i = 0; i + 1 < line.size(); ++i) grid().DrawSegment(line[i], line[i + 1], Material::kHedge, false, Material::kGround);
    const Polyline inner = Offset(line, 0.4);
    for (size_t i = 0; i + 1 < inner.size(); ++i) grid().DrawSegment(inner[i], inner[i + 1], Material::kHedge, false, Material::kGround);
  }

  void Boundary(const Polyline& line, Material m) {
    if (m == Material::kHedge) {
      Hedge(line);
      return;
    }
    for (size_t i = 0; i + 1 < line.size(); ++i) grid().DrawSegment(line[i], line[i + 1], m, true, Material::kGround);
  }

  // Buildings, boundaries and vegetation along one side (−1 left, +1 right) of an edge.
  void LineStreetSide(int edge_id, int side) {
    const RoadEdge& edge = city_->roads_.edges()[edge_id];
    const auto arc = ArcLengths(edge.centreline);
    const double length = arc.back();
    const auto& nodes = city_->roads_.nodes();
    auto clearance = [&](int node) { return nodes[node].roundabout_radius > 0 ? nodes[node].roundabout_radius + 16 : 15.0; };
    const double s_begin = clearance(edge.from), s_end = length - clearance(edge.to);
    if (s_end - s_begin < 10) return;

    const double u = rng_.Uniform();
    Side kind = Side::kDetached;
    double acc = config_.terrace_fraction;
    if (u < acc) kind = Side::kTerrace;
    else if (u < (acc += config_.commercial_fraction)) kind = Side::kCommercial;
    else if (u < (acc += config_.park_fraction)) kind = Side::kPark;
    else if (u < (acc += config_.wall_fraction)) kind = Side::kWall;
    else if (u < (acc += config_.open_fraction)) kind = Side::kOpen;
    const double front = edge.half_width + kPavementM;  // back of the pavement

    auto frame = [&](double s, Vec2* t, Vec2* n) {
      const Vec2 p = PointAt(edge.centreline, arc, s, t);
      *n = side > 0 ? RightOf(*t) : LeftOf(*t);
      return p;
    };
    auto side_line = [&](double s0, double s1, double d) {
      Polyline line;
      for (double s = s0; s <= s1 + 1e-9; s += 2.0) {
        Vec2 t, n;
        const Vec2 p = frame(std::min(s, s1), &t, &n);
        line.push_back(p + n * d);
      }
      return line;
    };

    if (kind == Side::kPark || kind == Side::kOpen) {
      if (kind == Side::kPark) {
        for (double s = s_begin; s < s_end; s += 2.0) {
          Vec2 t, n;
          const Vec2 p = frame(s, &t, &n);
          grid().DrawThickPolyline({p + n * (front + 0.5), p + n * (front + 55)}, 1.2, Material::kGrass, Material::kGround);
        }
        if (rng_.Bernoulli(0.5)) Hedge(side_line(s_begin, s_end, front + 0.6));
        const int trees = static_cast<int>((s_end - s_begin) / 12);
        for (int k = 0; k < trees; ++k) {
          Vec2 t, n;
          const Vec2 p = frame(rng_.Uniform(s_begin, s_end), &t, &n);
          Tree(p + n * rng_.Uniform(front + 4, front + 50), rng_.Uniform(2.0, 5.0), rng_.Uniform(0.4, 0.75));
        }
      } else if (rng_.Bernoulli(0.5)) {
        Boundary(side_line(s_begin, s_end, front + 0.3), Material::kFence);
      }
      return;
    }
    if (kind == Side::kWall) {
      double s = s_begin;
      while (s < s_end) {
        const double run = std::min(s_end, s + rng_.Uniform(25, 80));
        Boundary(side_line(s, run, front + 0.3), Material::kWall);
        s = run + rng_.Uniform(3, 6);  // a gate
      }
      for (double s2 = s_begin + 5; s2 < s_end; s2 += rng_.Uniform(7, 14)) {
        Vec2 t, n;
        const Vec2 p = frame(s2, &t, &n);
        Tree(p + n * (front + rng_.Uniform(4, 12)), rng_.Uniform(2.5, 4.5), 0.65);
      }
      return;
    }

    // Houses, terraces or commercial blocks.
    const double setback = kind == Side::kCommercial ? rng_.Uniform(0.5, 2.5)
                           : kind == Side::kTerrace  ? rng_.Uniform(1.5, 4.0)
                                                     : rng_.Uniform(4.0, 8.0);
    const Material boundary = kind == Side::kCommercial ? Material::kCount
                              : rng_.Bernoulli(0.55)    ? std::vector<Material>{Material::kWall, Material::kFence, Material::kHedge}[rng_.UniformInt(0, 2)]
                                                        : Material::kCount;
    int tmpl = kind == Side::kCommercial ? rng_.UniformInt(5, 6)
               : kind == Side::kTerrace  ? rng_.UniformInt(0, 2)
                                         : rng_.UniformInt(2, 4);
    double s = s_begin + rng_.Uniform(0, 4);
    while (true) {
      if (kind == Side::kDetached && rng_.Bernoulli(0.35)) tmpl = rng_.UniformInt(2, 4);
      if (kind == Side::kCommercial && rng_.Bernoulli(0.3)) tmpl = rng_.UniformInt(5, 6);
      const Template& t = templates_[tmpl];
      if (s + t.width > s_end) break;
      const double v0 = front + setback + rng_.Uniform(-0.3, 0.3);
      Vec2 tan, nrm;
      const Vec2 base = frame(s + t.width / 2, &tan, &nrm);
      Polygon poly;
      for (const auto& q : t.shape) poly.push_back(base + tan * (q.x - t.width / 2) + nrm * (v0 + q.y));
      const bool placed = grid().AreaIsFree(poly, Material::kGround);
      if (placed) {
        grid().DrawSolid(poly, Material::kBuilding, Material::kBuildingCorner);
        // Garden fences running back from the house, and the odd shed.
        if (kind != Side::kCommercial && rng_.Bernoulli(0.5)) {
          const Vec2 a = base + tan * (-t.width / 2 - 0.4) + nrm * (v0 + 2);
          grid().DrawSegment(a, a + nrm * rng_.Uniform(10, 22), Material::kFence, true, Material::kGround);
        }
        if (kind == Side::kDetached && rng_.Bernoulli(0.3)) {
          const Vec2 c = base + nrm * (v0 + 16 + rng_.Uniform(0, 5));
          const Polygon shed{c + tan * -1.5 + nrm * -1.2, c + tan * 1.5 + nrm * -1.2, c + tan * 1.5 + nrm * 1.2, c + tan * -1.5 + nrm * 1.2};
          if (grid().AreaIsFree(shed, Material::kGround)) grid().DrawSolid(shed, Material::kBuilding, Material::kBuildingCorner);
        }
        if (kind == Side::kDetached && rng_.Bernoulli(0.35)) {
          Tree(base + tan * rng_.Uniform(-3, 3) + nrm * (v0 + 20 + rng_.Uniform(0, 8)), rng_.Uniform(2, 4), 0.6);
        }
      }
      if (boundary != Material::kCount && (placed || rng_.Bernoulli(0.5))) {
        // Front boundary with a gap for the path / drive.
        const double gap = rng_.Uniform(1.2, 3.0);
        Boundary(side_line(s, s + std::max(0.5, t.width - gap), front + 0.3), boundary);
      }
      double gap = kind == Side::kTerrace ? (rng_.Bernoulli(0.15) ? rng_.Uniform(2, 4) : 0.0)
                   : kind == Side::kCommercial ? rng_.Uniform(3, 8)
                                               : rng_.Uniform(2.5, 6);
      if (rng_.Bernoulli(0.06)) gap += rng_.Uniform(10, 30);  // car park, open plot
      s += t.width + gap;
    }
  }

  // Block interiors (back gardens, yards): garages, sheds, trees and fences on
  // ground well away from the streets, seen through gaps between the houses.
  void BackLand() {
    auto& g = grid();
    const double extent = city_->extent_m_;
    const int count = static_cast<int>(extent * extent / 450.0);
    for (int k = 0; k < count; ++k) {
      const Vec2 p{rng_.Uniform(0, extent), rng_.Uniform(0, extent)};
      const double kind = rng_.Uniform();
      const double heading = rng_.Uniform(0, kPi);
      if (g.MaterialAt(p) != Material::kGround) continue;
      // Only well behind the frontages: nothing new in front gardens.
      bool near_road = false;
      for (int d = 0; d < 8 && !near_road; ++d) {
        for (double r : {8.0, 16.0}) {
          const Material m = g.MaterialAt(p + Direction(d * kPi / 4) * r);
          near_road |= m == Material::kAsphalt || m == Material::kPavement || m == Material::kKerb;
        }
      }
      if (near_road) continue;
      const Vec2 u = Direction(heading), v = RightOf(u);
      if (kind < 0.35) {
        Tree(p, rng_.Uniform(1.8, 4.5), rng_.Uniform(0.45, 0.75));
      } else if (kind < 0.6) {
        const double a = rng_.Uniform(1.2, 3.0), b = rng_.Uniform(1.0, 2.5);
        const Polygon shed{p - u * a - v * b, p + u * a - v * b, p + u * a + v * b, p - u * a + v * b};
        if (g.AreaIsFree(shed, Material::kGround)) g.DrawSolid(shed, Material::kBuilding, Material::kBuildingCorner);
      } else if (kind < 0.85) {
        g.DrawSegment(p, p + u * rng_.Uniform(6, 20), Material::kFence, true, Material::kGround);
      } else {
        Hedge({p, p + u * rng_.Uniform(4, 12)});
      }
    }
  }

  // Lamp posts, sign posts, street trees and parking slots along an edge.
  void StreetFurniture(int edge_id) {
    const RoadEdge& edge = city_->roads_.edges()[edge_id];
    const auto arc = ArcLengths(edge.centreline);
    const double length = arc.back();
    const double lamp_step = rng_.Uniform(26, 36);
    const int lamp_side = rng_.Bernoulli(0.5) ? 1 : -1;
    const bool staggered = rng_.Bernoulli(0.4);
    int k = 0;
    for (double s = 10; s < length - 10; s += lamp_step, ++k) {
      Vec2 t;
      const Vec2 p = PointAt(edge.centreline, arc, s, &t);
      const int side = staggered && (k % 2) ? -lamp_side : lamp_side;
      const Vec2 n = side > 0 ? RightOf(t) : LeftOf(t);
      city_->points_.push_back({p + n * (edge.half_width + 0.6), rng_.Uniform(1.5, 3.0)});
    }
    // Small street clutter on the pavements: bins, bollards, bike stands, bus stops.
    for (double s = 8 + rng_.Uniform(0, 10); s < length - 8; s += rng_.Uniform(8, 25)) {
      Vec2 t;
      const Vec2 p = PointAt(edge.centreline, arc, s, &t);
      const Vec2 n = rng_.Bernoulli(0.5) ? RightOf(t) : LeftOf(t);
      city_->points_.push_back({p + n * (edge.half_width + rng_.Uniform(0.4, kPavementM - 0.3)), rng_.Uniform(0.1, 0.8)});
    }
    if (rng_.Bernoulli(0.35)) {  // avenue of street trees
      const double step = rng_.Uniform(9, 14);
      for (double s = 14; s < length - 14; s += step) {
        for (int side : {-1, 1}) {
          Vec2 t;
          const Vec2 p = PointAt(edge.centreline, arc, s + rng_.Uniform(-1, 1), &t);
          const Vec2 n = side > 0 ? RightOf(t) : LeftOf(t);
          Tree(p + n * (edge.half_width + kPavementM - 0.7), rng_.Uniform(2.0, 3.5), 0.55);
        }
      }
    }
    for (int end : {0, 1}) {  // sign posts near junctions
      if (!rng_.Bernoulli(0.5)) continue;
      Vec2 t;
      const Vec2 p = PointAt(edge.centreline, arc, end ? length - 12 : 12, &t);
      city_->points_.push_back({p + RightOf(t) * (edge.half_width + 0.5) * (end ? -1 : 1), 1.2});
    }
    if (!edge.main_road) {
      for (int side : {-1, 1}) {
        if (!rng_.Bernoulli(0.6)) continue;
        for (double s = 20; s < length - 20; s += 6.0) {
          Vec2 t;
          const Vec2 p = PointAt(edge.centreline, arc, s, &t);
          const Vec2 n = side > 0 ? RightOf(t) : LeftOf(t);
          city_->parking_.push_back({p + n * (edge.half_width - 1.0), Bearing(t)});
        }
      }
    }
  }

  CityConfig config_;
  Rng rng_;
  City* city_;
  std::vector<Template> templates_;
};

City City::Generate(const CityConfig& config, uint64_t seed) {
  City city;
  city.seed_ = seed;
  CityBuilder(config, seed, &city).Build();
  return city;
}

City City::Empty(double extent_m, double cell_m, Material fill) {
  City city;
  city.extent_m_ = extent_m;
  const int cells = static_cast<int>(std::ceil(extent_m / cell_m));
  city.grid_ = MaterialGrid({0, 0}, cell_m, cells, cells, fill);
  city.BuildIndex();
  return city;
}

void City::BuildIndex() {
  bucket_rows_ = bucket_cols_ = std::max(1, static_cast<int>(std::ceil(extent_m_ / bucket_m_)));
  buckets_.assign(static_cast<size_t>(bucket_rows_) * bucket_cols_, {});
  for (size_t i = 0; i < points_.size(); ++i) {
    const int r = std::clamp(static_cast<int>(points_[i].position.x / bucket_m_), 0, bucket_rows_ - 1);
    const int c = std::clamp(static_cast<int>(points_[i].position.y / bucket_m_), 0, bucket_cols_ - 1);
    buckets_[static_cast<size_t>(r) * bucket_cols_ + c].push_back(static_cast<int>(i));
  }
}

void City::PointsNear(const Vec2& centre, double radius, std::vector<int>* out) const {
  if (buckets_.empty()) return;
  const int r0 = std::max(0, static_cast<int>((centre.x - radius) / bucket_m_));
  const int r1 = std::min(bucket_rows_ - 1, static_cast<int>((centre.x + radius) / bucket_m_));
  const int c0 = std::max(0, static_cast<int>((centre.y - radius) / bucket_m_));
  const int c1 = std::min(bucket_cols_ - 1, static_cast<int>((centre.y + radius) / bucket_m_));
  for (int r = r0; r <= r1; ++r) {
    for (int c = c0; c <= c1; ++c) {
      for (int i : buckets_[static_cast<size_t>(r) * bucket_cols_ + c]) {
        if ((points_[i].position - centre).Norm() <= radius) out->push_back(i);
      }
    }
  }
}

}  // namespace radarplace::sim
