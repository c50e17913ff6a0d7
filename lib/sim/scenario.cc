#include "lib/sim/scenario.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "lib/sim/city_settings.h"
#include "lib/sim/radar_settings.h"
#include "lib/sim/random.h"
#include "lib/sim/world_image.h"
#include "nlohmann/json.hpp"

namespace radarplace::sim {
namespace {

constexpr int64_t kFirstForayUs = 1547000000000000;  // January 2019, like the Oxford data
constexpr int64_t kForaySpacingUs = 86400LL * 1000000;
constexpr double kLaneOffsetM = 1.9;  // lane centre from the road centreline (keep left)

// Rounds junction corners to a few metres' radius and samples at 1 m.
Polyline SmoothRoute(const Polyline& raw) { return Resample(SmoothCorners(Resample(raw, 5.0), 3), 1.0); }

// Piecewise-constant speeds, changing at the given arc lengths.
struct SpeedProfile {
  std::vector<std::pair<double, double>> steps;  // (from s, speed)
  double At(double s) const {
    double v = steps.empty() ? 8.0 : steps.front().second;
    for (const auto& st : steps) {
      if (st.first <= s) v = st.second;
    }
    return v;
  }
};

// Arc lengths along `centre` nearest to each junction the route passes.
std::vector<std::pair<double, bool>> JunctionPositions(const RoadNetwork& net, const std::vector<RouteStep>& route,
                                                      int start, const Polyline& centre) {
  std::vector<std::pair<double, bool>> out;  // (s, is roundabout)
  const auto arc = ArcLengths(centre);
  int node = start;
  size_t hint = 0;
  for (size_t k = 0; k + 1 < route.size(); ++k) {
    node = net.OtherEnd(route[k].edge, node);
    const Vec2 p = net.nodes()[node].position;
    size_t best = hint;
    double best_d = 1e30;
    for (size_t i = hint; i < centre.size(); ++i) {
      const double d = (centre[i] - p).Norm();
      if (d < best_d) {
        best_d = d;
        best = i;
      }
      if (d > best_d + 200) break;
    }
    hint = best;
    out.push_back({arc[best], net.nodes()[node].roundabout_radius > 0});
  }
  return out;
}

class DriveBuilder {
 public:
  explicit DriveBuilder(const Polyline& centre) : centre_(centre), arc_(ArcLengths(centre)) {}
  double length() const { return arc_.back(); }

  // Drives centreline [s0, s1] forwards (or [s1 → s0] backwards), lane(s) metres to
  // the left of the direction of travel; `stops` are (s, idle seconds).
  void Leg(double s0, double s1, bool forward, const std::function<double(double)>& lane,
           const std::function<double(double)>& speed, const std::function<DriveSegment(double)>& label,
           const std::vector<std::pair<double, double>>& stops = {}) {
    const int n = std::max(1, static_cast<int>(std::ceil(std::abs(s1 - s0))));
    size_t next_stop = 0;
    for (int i = 0; i <= n; ++i) {
      const double s = forward ? s0 + (s1 - s0) * i / n : s1 - (s1 - s0) * i / n;
      Vec2 dir = (PointAt(centre_, arc_, s + 1.0, nullptr) - PointAt(centre_, arc_, s - 1.0, nullptr)).Normalized();
      if (!forward) dir = dir * -1.0;
      const Vec2 c = PointAt(centre_, arc_, s, nullptr);
      const Vec2 p = c + LeftOf(dir) * lane(s);
      if (!spec.path.empty() && (p - spec.path.back()).Norm() < 0.05) continue;
      spec.path.push_back(p);
      spec.speed_limit.push_back(speed(s));
      spec.segment.push_back(label(s));
      while (next_stop < stops.size() && stops[next_stop].first <= s + 0.5 && forward) {
        spec.stops.push_back({spec.path.size() - 1, stops[next_stop].second});
        ++next_stop;
      }
    }
  }

  // A U-turn at centreline s: swing across the road from the left lane of the
  // current direction to the left lane of the opposite one.
  void UTurn(double s, bool was_forward, double lane) {
    Vec2 f = (PointAt(centre_, arc_, s + 1.0, nullptr) - PointAt(centre_, arc_, s - 1.0, nullptr)).Normalized();
    if (!was_forward) f = f * -1.0;
    const Vec2 c = PointAt(centre_, arc_, s, nullptr);
    for (int k = 1; k < 16; ++k) {
      const double phi = kPi * k / 16;
      spec.path.push_back(c + LeftOf(f) * (lane * std::cos(phi)) + f * (lane * std::sin(phi)));
      spec.speed_limit.push_back(3.0);
      spec.segment.push_back(DriveSegment::kTurnAround);
    }
  }

  DriveSpec spec;

 private:
  const Polyline& centre_;
  std::vector<double> arc_;
};

int RandomStartNode(const RoadNetwork& net, Rng& rng) {
  for (int tries = 0; tries < 1000; ++tries) {
    const int n = rng.UniformInt(0, static_cast<int>(net.nodes().size()) - 1);
    if (!net.nodes()[n].edges.empty() && net.nodes()[n].roundabout_radius == 0) return n;
  }
  return net.NearestNode({0, 0});
}

int ScansIn(const Drive& drive, int64_t first_sweep_us, const RadarModel& model) {
  const int64_t span = drive.end_us() - first_sweep_us - model.SweepUs();
  return span < 0 ? 0 : static_cast<int>(span / model.SweepUs()) + 1;
}

SpeedProfile RandomSpeeds(const std::vector<std::pair<double, bool>>& junctions, double lo, double hi, Rng& rng) {
  SpeedProfile p;
  p.steps.push_back({0.0, rng.Uniform(lo, hi)});
  for (const auto& j : junctions) p.steps.push_back({j.first, rng.Uniform(lo, hi)});
  return p;
}

// Training forays alternate between starting anywhere and starting near `focus`
// (the test route), as real training data is driven over the same streets.
ForayPlan PlanTraining(const City& city, int index, int scans, uint64_t seed, const RadarModel& model,
                       const Vec2& focus) {
  const RoadNetwork& net = city.roads();
  Rng rng(seed);
  ForayPlan plan;
  plan.name = absl::StrFormat("train-%02d", index);
  plan.role = "train";
  plan.seed = seed;
  plan.first_sweep_us = kFirstForayUs + (index + 2) * kForaySpacingUs;
  double want_m = scans * 0.25 * 9.0 * 1.4 + 100;
  for (int attempt = 0; attempt < 4; ++attempt, want_m *= 1.8) {
    int start = RandomStartNode(net, rng);
    if (index % 2 == 0) {
      for (int tries = 0; tries < 200 && (net.nodes()[start].position - focus).Norm() > 300; ++tries) {
        start = RandomStartNode(net, rng);
      }
    }
    const auto route = net.RandomWalk(start, want_m, rng.Next());
    const Polyline centre = SmoothRoute(net.RoutePath(route));
    const auto junctions = JunctionPositions(net, route, start, centre);
    const SpeedProfile speeds = RandomSpeeds(junctions, 5.5, 13.0, rng);
    std::vector<std::pair<double, double>> stops{{0.0, rng.Uniform(2, 5)}};
    for (const auto& j : junctions) {
      if (!j.second && j.first > 15 && rng.Bernoulli(0.35)) stops.push_back({j.first - 9, rng.Uniform(2, 9)});
    }
    const double bias = rng.Uniform(-0.5, 0.4), amp = rng.Uniform(0.1, 0.45), period = rng.Uniform(60, 160),
                 phase = rng.Uniform(0, kTwoPi);
    DriveBuilder b(centre);
    b.Leg(0, b.length(), true, [&](double s) { return kLaneOffsetM + bias + amp * std::sin(kTwoPi * s / period + phase); },
          [&](double s) { return speeds.At(s); }, [](double) { return DriveSegment::kNormal; }, stops);
    b.spec.start_us = plan.first_sweep_us - 1000000;
    plan.drive = Drive::Build(b.spec);
    plan.num_scans = std::min(scans, ScansIn(plan.drive, plan.first_sweep_us, model));
    if (plan.num_scans >= scans || attempt == 3) {
      plan.drive.Truncate(plan.first_sweep_us + (plan.num_scans + 4) * model.SweepUs());
      SceneOptions so;
      so.parking_occupancy = rng.Uniform(0.3, 0.75);
      so.moving_vehicles = std::clamp(static_cast<int>(b.length() / 60), 4, 40);
      so.cross_traffic = std::clamp(static_cast<int>(b.length() / 60), 2, 30);
      so.foliage = rng.Uniform(0.6, 1.2);
      so.gain_db = rng.Uniform(-1, 1);
      so.noise_db = rng.Uniform(-1.5, 1.5);
      plan.scene = MakeScene(city, centre, plan.drive.start_us(), plan.drive.end_us(), so, rng.Next());
      break;
    }
  }
  return plan;
}

}  // namespace

absl::StatusOr<SimulationPreset> PresetByName(const std::string& name) {
  if (name == "tiny") return SimulationPreset{"tiny", 700, 2, 40, 40};
  if (name == "demo") return SimulationPreset{"demo", 1500, 3, 300, 300};
  if (name == "benchmark") return SimulationPreset{"benchmark", 1500, 6, 600, 800};
  return absl::InvalidArgumentError(absl::StrCat("unknown preset '", name, "' (expected tiny, demo or benchmark)"));
}

City MakeCity(const SimulationPreset& preset, uint64_t seed, CityConfig config) {
  config.roads.extent_m = preset.extent_m;
  return City::Generate(config, DeriveSeed(seed, 0xC1));
}

std::vector<ForayPlan> PlanForays(const City& city, const SimulationPreset& preset, uint64_t seed,
                                  const RadarModel& model, const QueryLayout& layout) {
  std::vector<ForayPlan> plans;
  // The test pair: one route, driven as map and (differently) as query.
  const RoadNetwork& net = city.roads();
  Rng rng(DeriveSeed(seed, 0x7E57));
  const int start = RandomStartNode(net, rng);
  for (int i = 0; i < preset.train_forays; ++i) {
    plans.push_back(PlanTraining(city, i, preset.train_scans, DeriveSeed(seed, 0x7A, i), model,
                                 net.nodes()[start].position));
  }
  const auto loop = net.Loop(start, preset.test_scans * 0.25 * 8.5 * 1.15 + 60, rng.Next());
  Polyline centre = SmoothRoute(net.RoutePath(loop));
  auto junctions = JunctionPositions(net, loop, start, centre);

  ForayPlan map;
  map.name = "map";
  map.role = "map";
  map.seed = DeriveSeed(seed, 0x3A9);
  map.first_sweep_us = kFirstForayUs;
  const SpeedProfile map_speeds = RandomSpeeds(junctions, 7.0, 11.0, rng);
  auto build_map = [&](const Polyline& c) {
    DriveBuilder b(c);
    b.Leg(0, b.length(), true, [](double s) { return kLaneOffsetM + 0.2 * std::sin(s / 23.0); },
          [&](double s) { return map_speeds.At(s); }, [](double) { return DriveSegment::kNormal; },
          {{0.0, 1.0}});
    b.spec.start_us = map.first_sweep_us - 1000000;
    return Drive::Build(b.spec);
  };
  map.drive = build_map(centre);
  // Keep only as much route as the map's scans cover, so map and query share it.
  const int64_t map_end_us = map.first_sweep_us + preset.test_scans * model.SweepUs();
  if (map.drive.end_us() > map_end_us) {
    const Vec2 end = map.drive.PoseAt(map_end_us).position;
    const auto arc = ArcLengths(centre);
    size_t cut = centre.size() - 1;
    double best = 1e30;
    for (size_t i = 0; i < centre.size(); ++i) {
      if ((centre[i] - end).Norm() < best) {
        best = (centre[i] - end).Norm();
        cut = i;
      }
    }
    // Never longer than it was: growing the polyline would append default (0, 0) points,
    // a straight drive through the city to its origin that the query would follow.
    centre.resize(std::min(centre.size(), std::max<size_t>(cut + 4, 20)));
    map.drive = build_map(centre);
  }
  map.num_scans = std::min(preset.test_scans, ScansIn(map.drive, map.first_sweep_us, model));
  junctions.erase(std::remove_if(junctions.begin(), junctions.end(),
                                 [&](const auto& j) { return j.first > ArcLengths(centre).back(); }),
                  junctions.end());

  ForayPlan query;
  query.name = "query";
  query.role = "query";
  query.seed = DeriveSeed(seed, 0x9E7);
  query.first_sweep_us = kFirstForayUs + kForaySpacingUs;
  {
    DriveBuilder b(centre);
    const double L = b.length();
    const double ol0 = layout.other_lane_begin * L, ol1 = layout.other_lane_end * L;
    const double turn = layout.turn_at * L, back_to = std::max(0.0, turn - layout.reversed_length * L);
    const double bias = rng.Uniform(0.3, 0.7) * (rng.Bernoulli(0.5) ? 1 : -1);
    const double ramp = std::clamp(0.08 * L, 10.0, 25.0);  // lane-change length
    auto lane = [&](double s) {
      double w = 0;  // 0 own lane, 1 other lane, with lane-change ramps
      if (s > ol0 - ramp && s < ol1 + ramp) {
        const double x = std::clamp(std::min(s - (ol0 - ramp), (ol1 + ramp) - s) / ramp, 0.0, 1.0);
        w = x * x * (3 - 2 * x);  // smoothstep: no kinks, so no needless braking
      }
      return kLaneOffsetM * (1 - 2 * w) + bias + 0.5 * std::sin(kTwoPi * s / 80.0);
    };
    const SpeedProfile speeds = RandomSpeeds(junctions, 6.0, 12.0, rng);
    std::vector<std::pair<double, double>> stops{{0.0, 0.5}};
    for (const auto& j : junctions) {
      if (!j.second && j.first > 15 && j.first < turn - 20 && rng.Bernoulli(0.3)) stops.push_back({j.first - 9, rng.Uniform(2, 6)});
    }
    b.Leg(0, turn, true, lane, [&](double s) { return speeds.At(s); },
          [&](double s) { return s >= ol0 && s <= ol1 ? DriveSegment::kOtherLane : DriveSegment::kNormal; }, stops);
    b.UTurn(turn, true, kLaneOffsetM);
    b.Leg(back_to, turn, false, [&](double) { return kLaneOffsetM + bias; }, [&](double s) { return speeds.At(s); },
          [](double) { return DriveSegment::kReversed; });
    b.spec.start_us = query.first_sweep_us - 1000000;
    query.drive = Drive::Build(b.spec);
  }
  // All of the query's drive: it must include the reversed stretch at its end.
  query.num_scans = std::min(3 * preset.test_scans, ScansIn(query.drive, query.first_sweep_us, model));
  query.drive.Truncate(query.first_sweep_us + (query.num_scans + 4) * model.SweepUs());
  map.drive.Truncate(map.first_sweep_us + (map.num_scans + 4) * model.SweepUs());

  // Seasonal and traffic differences between the two: summer map, winter query.
  const double route_m = ArcLengths(centre).back();
  SceneOptions map_scene{rng.Uniform(0.4, 0.7), std::clamp(static_cast<int>(route_m / 50), 4, 40), 1.15, 0.5, -0.5,
                         std::clamp(static_cast<int>(route_m / 60), 2, 25)};
  SceneOptions query_scene{rng.Uniform(0.3, 0.6), std::clamp(static_cast<int>(route_m / 40), 4, 40), 0.55, -0.7, 1.2,
                           std::clamp(static_cast<int>(route_m / 45), 2, 30)};
  map.scene = MakeScene(city, centre, map.drive.start_us(), map.drive.end_us(), map_scene, rng.Next());
  query.scene = MakeScene(city, centre, query.drive.start_us(), query.drive.end_us(), query_scene, rng.Next());
  plans.push_back(std::move(map));
  plans.push_back(std::move(query));
  return plans;
}

absl::StatusOr<SimulationSummary> Simulate(const SimulationOptions& options) {
  namespace fs = std::filesystem;
  using Clock = std::chrono::steady_clock;
  SimulationSummary summary;
  const auto t0 = Clock::now();
  if (auto s = CheckCityConfig(options.city); !s.ok()) return s;
  const City city = MakeCity(options.preset, options.seed, options.city);
  const RadarModel model{options.radar};
  const auto plans = PlanForays(city, options.preset, options.seed, model);
  const auto t1 = Clock::now();
  summary.world_s = std::chrono::duration<double>(t1 - t0).count();
  std::error_code ec;
  fs::create_directories(options.out_dir, ec);
  if (ec) return absl::InternalError(absl::StrCat("cannot create ", options.out_dir, ": ", ec.message()));
  if (auto s = WriteForays(options.out_dir, plans, city, model, options.threads, options.show_progress); !s.ok()) return s;
  summary.render_s = std::chrono::duration<double>(Clock::now() - t1).count();
  if (auto s = WriteWorldImage(options.out_dir + "/world.png", city, plans); !s.ok()) return s;

  nlohmann::json j;
  j["preset"] = options.preset.name;
  j["seed"] = options.seed;
  j["extent_m"] = options.preset.extent_m;
  j["radar"] = RadarSettings(options.radar);
  j["city"] = CitySettings(options.city);
  j["world_png"] = "world.png";
  j["utm"] = {{"zone", "30U"}, {"northing_origin", kUtmNorthingOrigin}, {"easting_origin", kUtmEastingOrigin}};
  j["forays"] = nlohmann::json::array();
  for (const auto& plan : plans) {
    ForaySummary f;
    f.name = plan.name;
    f.role = plan.role;
    f.scans = plan.num_scans;
    Vec2 last;
    for (int k = 0; k < plan.num_scans; ++k) {
      const int64_t t = plan.SweepStartUs(k, model) + model.SweepUs() / 2;
      const DrivePose p = plan.drive.PoseAt(t);
      if (k > 0) f.distance_m += (p.position - last).Norm();
      last = p.position;
      const DriveSegment seg = plan.drive.SegmentAt(t);
      f.reversed_scans += seg == DriveSegment::kReversed;
      f.other_lane_scans += seg == DriveSegment::kOtherLane;
      f.stationary_scans += p.speed < 0.05;
    }
    f.duration_s = plan.num_scans * model.SweepUs() * 1e-6;
    summary.forays.push_back(f);
    j["forays"].push_back({{"name", f.name}, {"role", f.role}, {"dir", f.name}, {"scans", f.scans},
                           {"duration_s", f.duration_s}, {"distance_m", f.distance_m},
                           {"reversed_scans", f.reversed_scans}, {"other_lane_scans", f.other_lane_scans},
                           {"stationary_scans", f.stationary_scans},
                           {"foliage", plan.scene.foliage}, {"gain_db", plan.scene.gain_db},
                           {"noise_db", plan.scene.noise_db}, {"parked_cars", plan.scene.parked.size()},
                           {"moving_vehicles", plan.scene.moving.size()}});
  }
  // No timings here: the whole output directory is a function of preset, seed, radar
  // and city settings.
  std::ofstream out(options.out_dir + "/simulation.json");
  out << j.dump(2) << "\n";
  if (!out) return absl::InternalError(absl::StrCat("cannot write ", options.out_dir, "/simulation.json"));
  return summary;
}

}  // namespace radarplace::sim
