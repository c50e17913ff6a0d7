#include "lib/sim/scene.h"

#include <algorithm>
#include <cmath>

#include "lib/sim/random.h"

namespace radarplace::sim {

bool Box::Intersect(const Vec2& origin, const Vec2& dir, double* t_in, double* t_out,
                    double* cos_incidence) const {
  const Vec2 ax = Direction(heading), ay = RightOf(ax);
  const Vec2 o = origin - centre;
  const double ox = o.Dot(ax), oy = o.Dot(ay);
  const double dx = dir.Dot(ax), dy = dir.Dot(ay);
  double lo = -1e30, hi = 1e30;
  int entry_axis = 0;
  auto slab = [&](double oo, double d, double half, int axis) {
    if (std::abs(d) < 1e-12) return std::abs(oo) <= half;
    double a = (-half - oo) / d, b = (half - oo) / d;
    if (a > b) std::swap(a, b);
    if (a > lo) {
      lo = a;
      entry_axis = axis;
    }
    hi = std::min(hi, b);
    return true;
  };
  if (!slab(ox, dx, half_length, 0) || !slab(oy, dy, half_width, 1)) return false;
  if (lo > hi || hi <= 0) return false;
  *t_in = std::max(0.0, lo);
  *t_out = hi;
  *cos_incidence = std::abs(entry_axis == 0 ? dx : dy);
  return true;
}

bool MovingVehicle::BoxAt(int64_t t_us, Box* box) const {
  const double s = s0 + speed * 1e-6 * static_cast<double>(t_us - t0_us);
  if (s < 0 || s > arc->back()) return false;
  Vec2 tangent;
  const Vec2 p = PointAt(*path, *arc, s, &tangent);
  const Vec2 dir = speed >= 0 ? tangent : tangent * -1.0;
  *box = shape;
  box->centre = p + RightOf(tangent) * lateral;
  box->heading = Bearing(dir);
  return true;
}

Scene MakeScene(const City& city, const Polyline& route, int64_t t_begin_us, int64_t t_end_us,
                const SceneOptions& options, uint64_t seed) {
  Rng rng(seed);
  Scene scene;
  scene.foliage = options.foliage;
  scene.gain_db = options.gain_db;
  scene.noise_db = options.noise_db;
  for (const auto& slot : city.parking()) {
    if (!rng.Bernoulli(options.parking_occupancy)) continue;
    Box car;
    car.centre = slot.position + Direction(slot.heading) * rng.Uniform(-0.6, 0.6);
    car.heading = slot.heading + rng.Normal(0, 0.03);
    const bool van = rng.Bernoulli(0.12);
    car.half_length = van ? rng.Uniform(2.6, 3.1) : rng.Uniform(2.0, 2.4);
    car.half_width = van ? 1.0 : rng.Uniform(0.85, 0.95);
    car.rcs = rng.Uniform(0.4, 1.0);
    scene.parked.push_back(car);
  }
  if (route.size() >= 2 && options.moving_vehicles > 0) {
    auto path = std::make_shared<const Polyline>(route);
    auto arc = std::make_shared<const std::vector<double>>(ArcLengths(route));
    const double duration_s = 1e-6 * static_cast<double>(t_end_us - t_begin_us);
    for (int k = 0; k < options.moving_vehicles; ++k) {
      MovingVehicle v;
      v.path = path;
      v.arc = arc;
      const bool oncoming = rng.Bernoulli(0.6);
      const double speed = rng.Uniform(6, 13);
      v.speed = oncoming ? -speed : speed;
      v.t0_us = t_begin_us;
      // Spread start points so that traffic is met all along the drive.
      const double when = rng.Uniform(0, duration_s);
      const double ego_s = arc->back() * (duration_s > 0 ? when / duration_s : 0.0);
      v.s0 = std::clamp(ego_s - v.speed * when + rng.Uniform(-60, 60), 0.0, arc->back());
      // Everyone keeps left: oncoming traffic is to the right of the route direction.
      v.lateral = oncoming ? rng.Uniform(1.5, 2.2) : -rng.Uniform(1.5, 2.2);
      const bool bus = rng.Bernoulli(0.1);
      v.shape.half_length = bus ? 5.5 : rng.Uniform(2.0, 2.5);
      v.shape.half_width = bus ? 1.25 : 0.9;
      v.shape.rcs = bus ? 1.5 : rng.Uniform(0.4, 1.0);
      scene.moving.push_back(v);
    }
  }
  // Cross traffic: vehicles on streets the route passes near (junctions, side roads).
  const auto& edges = city.roads().edges();
  for (int k = 0; k < options.cross_traffic && !route.empty() && !edges.empty(); ++k) {
    const Vec2 near = route[rng.UniformInt(0, static_cast<int>(route.size()) - 1)];
    int best = -1;
    double best_d = 1e30;
    for (int tries = 0; tries < 12; ++tries) {
      const int e = rng.UniformInt(0, static_cast<int>(edges.size()) - 1);
      const auto& line = edges[e].centreline;
      const double d = (line[line.size() / 2] - near).Norm();
      if (d < best_d) {
        best_d = d;
        best = e;
      }
    }
    if (best < 0 || best_d > 250) continue;
    MovingVehicle v;
    v.path = std::make_shared<const Polyline>(edges[best].centreline);
    v.arc = std::make_shared<const std::vector<double>>(ArcLengths(*v.path));
    const bool backwards = rng.Bernoulli(0.5);
    v.speed = rng.Uniform(5, 12) * (backwards ? -1 : 1);
    v.lateral = backwards ? rng.Uniform(1.5, 2.2) : -rng.Uniform(1.5, 2.2);
    const double duration_s = 1e-6 * static_cast<double>(t_end_us - t_begin_us);
    v.t0_us = t_begin_us + static_cast<int64_t>(rng.Uniform(0, std::max(1.0, duration_s)) * 1e6);
    v.s0 = backwards ? v.arc->back() : 0.0;
    v.shape.half_length = rng.Uniform(2.0, 2.5);
    v.shape.half_width = 0.9;
    v.shape.rcs = rng.Uniform(0.4, 1.0);
    scene.moving.push_back(v);
  }
  return scene;
}

}  // namespace radarplace::sim
