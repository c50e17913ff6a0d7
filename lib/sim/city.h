// A seeded synthetic city: road network, the rasterised static world (buildings,
// walls, fences, hedges, trees, kerbs, parks), point scatterers (lamp posts, sign
// posts, tree trunks) and kerbside parking slots that forays fill with cars.
//
// Streets are lined from a small set of repeated building templates with constant
// setbacks per street, so many places look alike (perceptual aliasing).
// Immutable after generation; const access is thread-safe.
#pragma once

#include <cstdint>
#include <vector>

#include "lib/sim/geometry.h"
#include "lib/sim/material_grid.h"
#include "lib/sim/road_network.h"

namespace radarplace::sim {

struct PointScatterer {
  Vec2 position;
  double rcs = 1.0;  // linear, relative to a 0.25 m facade cell at normal incidence
};

struct ParkingSlot {
  Vec2 position;   // centre of a parked car
  double heading;  // bearing of the car's long axis
};

struct CityConfig {
  RoadNetworkConfig roads;
  double cell_m = 0.25;
  // Street-side character probabilities (the rest are detached houses).
  double terrace_fraction = 0.32;
  double commercial_fraction = 0.12;
  double park_fraction = 0.10;
  double wall_fraction = 0.08;
  double open_fraction = 0.08;
};

class City {
 public:
  static City Generate(const CityConfig& config, uint64_t seed);
  // An empty world of `extent_m` square filled with `fill`; tests draw into it.
  static City Empty(double extent_m, double cell_m, Material fill);

  uint64_t seed() const { return seed_; }
  double extent_m() const { return extent_m_; }
  const RoadNetwork& roads() const { return roads_; }
  const MaterialGrid& grid() const { return grid_; }
  MaterialGrid& mutable_grid() { return grid_; }
  const std::vector<PointScatterer>& points() const { return points_; }
  const std::vector<ParkingSlot>& parking() const { return parking_; }

  // Adds a point scatterer (e.g. a pole); call BuildIndex() after the last one.
  void AddPoint(const PointScatterer& p) { points_.push_back(p); }
  void BuildIndex();
  // Indices of point scatterers within `radius` of `centre` (appended to `out`).
  void PointsNear(const Vec2& centre, double radius, std::vector<int>* out) const;

 private:
  friend class CityBuilder;
  uint64_t seed_ = 0;
  double extent_m_ = 0;
  RoadNetwork roads_;
  MaterialGrid grid_;
  std::vector<PointScatterer> points_;
  std::vector<ParkingSlot> parking_;
  // Buckets of point indices on a coarse grid for range culling.
  double bucket_m_ = 40;
  int bucket_rows_ = 0, bucket_cols_ = 0;
  std::vector<std::vector<int>> buckets_;
};

}  // namespace radarplace::sim
