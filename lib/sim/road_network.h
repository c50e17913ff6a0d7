// The city's road graph: junction nodes joined by road edges whose centrelines
// are polylines (straight, gently warped or clearly curved), some junctions being
// roundabouts. Routes through the graph become the vehicles' driving paths.
// A plain value type; const methods are thread-safe.
#pragma once

#include <cstdint>
#include <vector>

#include "lib/sim/geometry.h"

namespace radarplace::sim {

struct RoadNode {
  Vec2 position;
  double roundabout_radius = 0;  // > 0: a roundabout whose ring has this radius
  std::vector<int> edges;        // incident edge ids
};

struct RoadEdge {
  int from = 0;
  int to = 0;
  Polyline centreline;  // from → to, sampled about every 2 m
  double half_width = 4.0;  // carriageway half width, metres
  bool main_road = false;
  double length() const;
};

// One edge of a route, traversed forwards (from → to) or backwards.
struct RouteStep {
  int edge = 0;
  bool forward = true;
};

struct RoadNetworkConfig {
  double extent_m = 1500;     // square side
  double block_m = 165;       // mean junction spacing
  double jitter_m = 32;       // random displacement of junctions
  double warp_m = 28;         // amplitude of the smooth large-scale warp
  double remove_fraction = 0.14;
  double diagonal_fraction = 0.10;
  double curved_fraction = 0.25;
  double roundabout_fraction = 0.12;
};

class RoadNetwork {
 public:
  static RoadNetwork Generate(const RoadNetworkConfig& config, uint64_t seed);

  const std::vector<RoadNode>& nodes() const { return nodes_; }
  const std::vector<RoadEdge>& edges() const { return edges_; }
  int OtherEnd(int edge, int node) const;

  // Shortest route from node a to node b by length, avoiding `banned` edges;
  // empty when unreachable (or a == b).
  std::vector<RouteStep> ShortestRoute(int a, int b, const std::vector<bool>& banned = {}) const;
  // Node a route ends at, given the node it starts from.
  int EndNode(const std::vector<RouteStep>& route, int start) const;
  // The centreline of a route, with corners at plain junctions rounded and a
  // clockwise loop around each roundabout's island; resampled at ~1 m.
  Polyline RoutePath(const std::vector<RouteStep>& route) const;
  double RouteLength(const std::vector<RouteStep>& route) const;
  // A random walk of at least `length_m` from `start` that avoids immediate
  // U-turns and prefers going straight on.
  std::vector<RouteStep> RandomWalk(int start, double length_m, uint64_t seed) const;
  // A closed loop of roughly `length_m` through `start` (two disjoint shortest routes).
  std::vector<RouteStep> Loop(int start, double length_m, uint64_t seed) const;
  // Node nearest a point.
  int NearestNode(const Vec2& p) const;

 private:
  std::vector<RoadNode> nodes_;
  std::vector<RoadEdge> edges_;
};

}  // namespace radarplace::sim
