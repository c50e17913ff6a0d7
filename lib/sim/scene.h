// What changes between forays in the same city: parked cars, moving traffic,
// the season's foliage strength and the receiver gain. The static city is shared.
// A plain value type; const methods are thread-safe.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "lib/sim/city.h"
#include "lib/sim/geometry.h"

namespace radarplace::sim {

// An oriented box (a car, van or bus) seen from above.
struct Box {
  Vec2 centre;
  double heading = 0;      // bearing of the long axis
  double half_length = 2.2;
  double half_width = 0.9;
  double rcs = 0.6;        // linear, like a facade cell at normal incidence

  // Ray–box intersection (slab test in the box frame). On a hit returns true with
  // the entry/exit distances and the cosine between the ray and the entry face normal.
  bool Intersect(const Vec2& origin, const Vec2& dir, double* t_in, double* t_out,
                 double* cos_incidence) const;
};

// A vehicle driving along a path at constant speed (it leaves the scene at the path's ends).
struct MovingVehicle {
  std::shared_ptr<const Polyline> path;
  std::shared_ptr<const std::vector<double>> arc;
  double s0 = 0;          // arc length at t0
  double speed = 10;      // m/s along the path (negative: towards its start)
  int64_t t0_us = 0;
  double lateral = 0;     // metres to the right of the path direction
  Box shape;
  // The box at a time; false when off the path.
  bool BoxAt(int64_t t_us, Box* box) const;
};

struct Scene {
  double foliage = 1.0;   // seasonal factor on vegetation scattering and opacity
  double gain_db = 0.0;   // receiver gain offset of this foray
  double noise_db = 0.0;  // noise-floor offset of this foray (temperature, rain, interference)
  std::vector<Box> parked;
  std::vector<MovingVehicle> moving;
};

struct SceneOptions {
  double parking_occupancy = 0.5;  // fraction of kerbside slots holding a car
  int moving_vehicles = 12;        // traffic along the ego route
  double foliage = 1.0;
  double gain_db = 0.0;
  double noise_db = 0.0;
  int cross_traffic = 10;          // vehicles on other streets near the route
};

// Fills the city's parking slots and puts traffic on `route` (the ego vehicle's
// centreline path), both directions, over the time span [t_begin, t_end].
Scene MakeScene(const City& city, const Polyline& route, int64_t t_begin_us, int64_t t_end_us,
                const SceneOptions& options, uint64_t seed);

}  // namespace radarplace::sim
