#include "lib/sim/road_network.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <queue>

#include "lib/sim/random.h"

namespace radarplace::sim {

double RoadEdge::length() const {
  double len = 0;
  for (size_t i = 1; i < centreline.size(); ++i) len += (centreline[i] - centreline[i - 1]).Norm();
  return len;
}

namespace {

// A smooth large-scale distortion shared by nodes and road samples, so straight
// grid streets become gentle curves while junctions stay on their roads.
struct Warp {
  double amp, k1, k2, k3, p1, p2, p3;
  Vec2 operator()(const Vec2& p) const {
    return {p.x + amp * std::sin(k1 * p.y + p1) + 0.5 * amp * std::sin(k3 * (p.x + p.y) + p3),
            p.y + amp * std::sin(k2 * p.x + p2)};
  }
};

bool Connected(const std::vector<RoadNode>& nodes, const std::vector<RoadEdge>& edges,
               const std::vector<bool>& alive) {
  std::vector<std::vector<int>> adj(nodes.size());
  for (size_t e = 0; e < edges.size(); ++e) {
    if (!alive[e]) continue;
    adj[edges[e].from].push_back(edges[e].to);
    adj[edges[e].to].push_back(edges[e].from);
  }
  std::vector<bool> seen(nodes.size(), false);
  std::vector<int> stack{0};
  seen[0] = true;
  size_t count = 1;
  while (!stack.empty()) {
    const int n = stack.back();
    stack.pop_back();
    for (int m : adj[n]) {
      if (!seen[m]) {
        seen[m] = true;
        ++count;
        stack.push_back(m);
      }
    }
  }
  return count == nodes.size();
}

}  // namespace

RoadNetwork RoadNetwork::Generate(const RoadNetworkConfig& config, uint64_t seed) {
  Rng rng(DeriveSeed(seed, 0x0AD5));
  const double margin = 70;
  const int n = std::max(2, static_cast<int>(std::round((config.extent_m - 2 * margin) / config.block_m)) + 1);
  const double spacing = (config.extent_m - 2 * margin) / (n - 1);
  const Warp warp{config.warp_m, kTwoPi / rng.Uniform(500, 900), kTwoPi / rng.Uniform(500, 900),
                  kTwoPi / rng.Uniform(700, 1200), rng.Uniform(0, kTwoPi), rng.Uniform(0, kTwoPi),
                  rng.Uniform(0, kTwoPi)};

  // Jittered lattice of junctions (unwarped coordinates for now).
  std::vector<Vec2> raw(n * n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      const bool border = i == 0 || j == 0 || i == n - 1 || j == n - 1;
      const double jit = border ? config.jitter_m * 0.4 : config.jitter_m;
      raw[i * n + j] = {margin + i * spacing + rng.Uniform(-jit, jit),
                        margin + j * spacing + rng.Uniform(-jit, jit)};
    }
  }
  struct Candidate {
    int a, b;
    bool main;
  };
  std::vector<Candidate> cand;
  const int main_row = rng.UniformInt(1, std::max(1, n - 2));
  const int main_col = rng.UniformInt(1, std::max(1, n - 2));
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      if (j + 1 < n) cand.push_back({i * n + j, i * n + j + 1, i == main_row || i == 0});
      if (i + 1 < n) cand.push_back({i * n + j, (i + 1) * n + j, j == main_col});
      if (i + 1 < n && j + 1 < n && rng.Bernoulli(config.diagonal_fraction)) {
        if (rng.Bernoulli(0.5)) {
          cand.push_back({i * n + j, (i + 1) * n + j + 1, false});
        } else {
          cand.push_back({i * n + j + 1, (i + 1) * n + j, false});
        }
      }
    }
  }

  RoadNetwork net;
  net.nodes_.resize(raw.size());
  for (size_t k = 0; k < raw.size(); ++k) net.nodes_[k].position = warp(raw[k]);
  for (const auto& c : cand) {
    RoadEdge e;
    e.from = c.a;
    e.to = c.b;
    e.main_road = c.main;
    e.half_width = c.main ? 5.5 : rng.Uniform(3.4, 4.2);
    // Straight, or a clear bend (quadratic Bézier with a sideways control point).
    const Vec2 a = raw[c.a], b = raw[c.b];
    const Vec2 d = b - a;
    const double bulge = rng.Bernoulli(config.curved_fraction) ? rng.Uniform(0.12, 0.28) * (rng.Bernoulli(0.5) ? 1 : -1) : 0.0;
    const Vec2 ctrl = (a + b) * 0.5 + RightOf(d.Normalized()) * (bulge * d.Norm());
    const int samples = std::max(2, static_cast<int>(d.Norm() / 2.0));
    for (int s = 0; s <= samples; ++s) {
      const double t = static_cast<double>(s) / samples;
      const Vec2 p = a * ((1 - t) * (1 - t)) + ctrl * (2 * t * (1 - t)) + b * (t * t);
      e.centreline.push_back(warp(p));
    }
    net.edges_.push_back(std::move(e));
  }

  // Remove some streets (making T-junctions and dead-end-free irregular blocks),
  // never disconnecting the city or leaving a node with fewer than two roads.
  std::vector<bool> alive(net.edges_.size(), true);
  std::vector<int> degree(net.nodes_.size(), 0);
  for (const auto& e : net.edges_) {
    ++degree[e.from];
    ++degree[e.to];
  }
  std::vector<int> order(net.edges_.size());
  for (size_t k = 0; k < order.size(); ++k) order[k] = static_cast<int>(k);
  for (size_t k = order.size(); k > 1; --k) std::swap(order[k - 1], order[rng.Next() % k]);
  const int to_remove = static_cast<int>(config.remove_fraction * net.edges_.size());
  int removed = 0;
  for (int e : order) {
    if (removed >= to_remove) break;
    const auto& edge = net.edges_[e];
    if (edge.main_road || degree[edge.from] <= 2 || degree[edge.to] <= 2) continue;
    alive[e] = false;
    if (!Connected(net.nodes_, net.edges_, alive)) {
      alive[e] = true;
      continue;
    }
    --degree[edge.from];
    --degree[edge.to];
    ++removed;
  }
  std::vector<RoadEdge> kept;
  for (size_t e = 0; e < net.edges_.size(); ++e) {
    if (alive[e]) kept.push_back(std::move(net.edges_[e]));
  }
  net.edges_ = std::move(kept);
  for (size_t e = 0; e < net.edges_.size(); ++e) {
    net.nodes_[net.edges_[e].from].edges.push_back(static_cast<int>(e));
    net.nodes_[net.edges_[e].to].edges.push_back(static_cast<int>(e));
  }
  for (auto& node : net.nodes_) {
    if (node.edges.size() >= 3 && rng.Bernoulli(config.roundabout_fraction)) {
      node.roundabout_radius = rng.Uniform(11, 15);
    }
  }
  return net;
}

int RoadNetwork::OtherEnd(int edge, int node) const {
  return edges_[edge].from == node ? edges_[edge].to : edges_[edge].from;
}

int RoadNetwork::NearestNode(const Vec2& p) const {
  int best = 0;
  double best_d = std::numeric_limits<double>::max();
  for (size_t k = 0; k < nodes_.size(); ++k) {
    const double d = (nodes_[k].position - p).Norm();
    if (d < best_d && !nodes_[k].edges.empty()) {
      best_d = d;
      best = static_cast<int>(k);
    }
  }
  return best;
}

std::vector<RouteStep> RoadNetwork::ShortestRoute(int a, int b, const std::vector<bool>& banned) const {
  const double inf = std::numeric_limits<double>::max();
  std::vector<double> dist(nodes_.size(), inf);
  std::vector<int> via(nodes_.size(), -1);
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
  dist[a] = 0;
  queue.push({0, a});
  while (!queue.empty()) {
    auto [d, n] = queue.top();
    queue.pop();
    if (d > dist[n]) continue;
    for (int e : nodes_[n].edges) {
      if (!banned.empty() && banned[e]) continue;
      const int m = OtherEnd(e, n);
      const double nd = d + edges_[e].length();
      if (nd < dist[m]) {
        dist[m] = nd;
        via[m] = e;
        queue.push({nd, m});
      }
    }
  }
  std::vector<RouteStep> route;
  if (a == b || dist[b] == inf) return route;
  for (int n = b; n != a;) {
    const int e = via[n];
    const int prev = OtherEnd(e, n);
    route.push_back({e, edges_[e].from == prev});
    n = prev;
  }
  std::reverse(route.begin(), route.end());
  return route;
}

int RoadNetwork::EndNode(const std::vector<RouteStep>& route, int start) const {
  int n = start;
  for (const auto& s : route) n = OtherEnd(s.edge, n);
  return n;
}

double RoadNetwork::RouteLength(const std::vector<RouteStep>& route) const {
  double len = 0;
  for (const auto& s : route) len += edges_[s.edge].length();
  return len;
}

Polyline RoadNetwork::RoutePath(const std::vector<RouteStep>& route) const {
  Polyline path;
  if (route.empty()) return path;
  std::vector<Polyline> pieces;
  std::vector<int> junctions;  // node between piece k and k+1
  for (const auto& s : route) {
    Polyline p = edges_[s.edge].centreline;
    if (!s.forward) std::reverse(p.begin(), p.end());
    pieces.push_back(std::move(p));
    junctions.push_back(s.forward ? edges_[s.edge].to : edges_[s.edge].from);
  }
  // Trim pieces where they enter a roundabout ring, so the arc replaces the centre.
  auto trim_end = [](Polyline& p, const Vec2& c, double r) {
    while (p.size() > 2 && (p.back() - c).Norm() < r) p.pop_back();
  };
  auto trim_start = [](Polyline& p, const Vec2& c, double r) {
    size_t k = 0;
    while (k + 2 < p.size() && (p[k] - c).Norm() < r) ++k;
    p.erase(p.begin(), p.begin() + k);
  };
  for (size_t k = 0; k + 1 < pieces.size(); ++k) {
    const RoadNode& node = nodes_[junctions[k]];
    if (node.roundabout_radius > 0) {
      trim_end(pieces[k], node.position, node.roundabout_radius);
      trim_start(pieces[k + 1], node.position, node.roundabout_radius);
    }
  }
  for (size_t k = 0; k < pieces.size(); ++k) {
    for (const auto& p : pieces[k]) {
      if (path.empty() || (p - path.back()).Norm() > 1e-6) path.push_back(p);
    }
    if (k + 1 < pieces.size()) {
      const RoadNode& node = nodes_[junctions[k]];
      if (node.roundabout_radius > 0) {
        // Clockwise seen from above = increasing bearing (UK roundabouts).
        const double r = node.roundabout_radius;
        const double b_in = Bearing(pieces[k].back() - node.position);
        double b_out = Bearing(pieces[k + 1].front() - node.position);
        while (b_out <= b_in + 0.3) b_out += kTwoPi;
        for (double b = b_in; b < b_out; b += 1.0 / r) path.push_back(node.position + Direction(b) * r);
      }
    }
  }
  return Resample(path, 1.0);
}

std::vector<RouteStep> RoadNetwork::RandomWalk(int start, double length_m, uint64_t seed) const {
  Rng rng(seed);
  std::vector<RouteStep> route;
  int node = start;
  int came_by = -1;
  double len = 0;
  while (len < length_m) {
    const auto& incident = nodes_[node].edges;
    if (incident.empty()) break;
    Vec2 heading{0, 0};
    if (came_by >= 0) {
      const auto& line = edges_[came_by].centreline;
      heading = edges_[came_by].to == node ? (line.back() - line[line.size() - 2]).Normalized()
                                           : (line.front() - line[1]).Normalized();
    }
    std::vector<double> weight(incident.size(), 0.0);
    double total = 0;
    for (size_t k = 0; k < incident.size(); ++k) {
      const int e = incident[k];
      if (e == came_by && incident.size() > 1) continue;
      const auto& line = edges_[e].centreline;
      const Vec2 out = edges_[e].from == node ? (line[1] - line[0]).Normalized()
                                              : (line[line.size() - 2] - line.back()).Normalized();
      const double turn = came_by >= 0 ? std::acos(std::clamp(heading.Dot(out), -1.0, 1.0)) : 0.0;
      weight[k] = std::exp(-turn / 0.7) + 0.15;
      total += weight[k];
    }
    double pick = rng.Uniform() * total;
    size_t chosen = 0;
    for (size_t k = 0; k < incident.size(); ++k) {
      if (weight[k] <= 0) continue;
      chosen = k;
      pick -= weight[k];
      if (pick <= 0) break;
    }
    const int e = incident[chosen];
    route.push_back({e, edges_[e].from == node});
    len += edges_[e].length();
    came_by = e;
    node = OtherEnd(e, node);
  }
  return route;
}

std::vector<RouteStep> RoadNetwork::Loop(int start, double length_m, uint64_t seed) const {
  Rng rng(seed);
  // Candidates ordered by how well a there-and-back-by-another-way loop fits.
  std::vector<std::pair<double, int>> scored;
  for (size_t k = 0; k < nodes_.size(); ++k) {
    if (static_cast<int>(k) == start || nodes_[k].edges.empty()) continue;
    const double d = (nodes_[k].position - nodes_[start].position).Norm();
    scored.push_back({std::abs(d - length_m / 3.2) + rng.Uniform(0, 40), static_cast<int>(k)});
  }
  std::sort(scored.begin(), scored.end());
  for (size_t i = 0; i < std::min<size_t>(scored.size(), 12); ++i) {
    const int b = scored[i].second;
    auto there = ShortestRoute(start, b);
    if (there.empty()) continue;
    std::vector<bool> banned(edges_.size(), false);
    for (const auto& s : there) banned[s.edge] = true;
    auto back = ShortestRoute(b, start, banned);
    if (back.empty()) continue;
    there.insert(there.end(), back.begin(), back.end());
    return there;
  }
  return RandomWalk(start, length_m, seed);
}

}  // namespace radarplace::sim
