#include "lib/sequence/route_track.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>

#include "absl/strings/str_cat.h"

namespace radarplace::sequence {
namespace {

double Wrap(double a) {
  a = std::fmod(a + M_PI, 2 * M_PI);
  if (a <= 0) a += 2 * M_PI;
  return a - M_PI;
}

}  // namespace

int64_t RouteTrack::BucketKey(int64_t bx, int64_t by) const {
  // Buckets of a few metres: ±2^31 buckets per axis cover any metric frame.
  return static_cast<int64_t>((static_cast<uint64_t>(bx) << 32) |
                              (static_cast<uint64_t>(by) & 0xffffffffull));
}

absl::StatusOr<RouteTrack> RouteTrack::Build(const std::vector<TrackPlace>& places,
                                             const TrackOptions& options) {
  if (places.empty()) return absl::InvalidArgumentError("places: empty route");
  if (!(options.cell_m > 0) || !std::isfinite(options.cell_m)) {
    return absl::InvalidArgumentError(absl::StrCat("cell_m: expected > 0, got ", options.cell_m));
  }
  if (!(options.twin_radius_m > 0) || !std::isfinite(options.twin_radius_m)) {
    return absl::InvalidArgumentError(
        absl::StrCat("twin_radius_m: expected > 0, got ", options.twin_radius_m));
  }
  if (!(options.nominal_speed_mps > 0)) {
    return absl::InvalidArgumentError(
        absl::StrCat("nominal_speed_mps: expected > 0, got ", options.nominal_speed_mps));
  }
  if (options.max_places_per_cell < 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("max_places_per_cell: expected >= 1, got ", options.max_places_per_cell));
  }
  for (size_t i = 0; i < places.size(); ++i) {
    const radar::Pose2D& p = places[i].pose;
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.yaw)) {
      return absl::InvalidArgumentError(absl::StrCat("places[", i, "].pose: not finite"));
    }
  }

  RouteTrack t;
  t.options_ = options;
  t.cell_of_place_.assign(places.size(), 0);
  for (const TrackPlace& p : places) t.place_poses_.push_back(p.pose);
  // Runs in order of first appearance, places of each in time order (stable by index).
  std::map<std::string, int> run_ids;
  std::vector<std::vector<int64_t>> members;
  for (size_t i = 0; i < places.size(); ++i) {
    auto [it, added] = run_ids.emplace(places[i].run, static_cast<int>(members.size()));
    if (added) members.emplace_back();
    members[it->second].push_back(static_cast<int64_t>(i));
  }
  const double cell = options.cell_m;
  for (size_t r = 0; r < members.size(); ++r) {
    std::vector<int64_t>& m = members[r];
    std::stable_sort(m.begin(), m.end(), [&](int64_t a, int64_t b) {
      return places[a].timestamp_us < places[b].timestamp_us;
    });
    bool has_poses = false;
    for (int64_t i : m) {
      const radar::Pose2D& p = places[i].pose;
      const radar::Pose2D& q = places[m.front()].pose;
      has_poses = has_poses || p.x != q.x || p.y != q.y;
    }
    std::vector<double> s(m.size(), 0.0);
    for (size_t k = 1; k < m.size(); ++k) {
      const TrackPlace &a = places[m[k - 1]], &b = places[m[k]];
      s[k] = s[k - 1] + (has_poses ? std::hypot(b.pose.x - a.pose.x, b.pose.y - a.pose.y)
                                   : 1e-6 * (b.timestamp_us - a.timestamp_us) *
                                         options.nominal_speed_mps);
    }
    Run run;
    run.name = places[m.front()].run;
    run.first_cell = static_cast<int64_t>(t.cells_.size());
    run.num_cells = static_cast<int64_t>(std::floor(s.back() / cell)) + 1;
    run.has_poses = has_poses;
    std::vector<std::vector<int64_t>> in_cell(run.num_cells);
    for (size_t k = 0; k < m.size(); ++k) {
      const int64_t c = std::min<int64_t>(run.num_cells - 1, static_cast<int64_t>(s[k] / cell));
      in_cell[c].push_back(static_cast<int64_t>(k));
      t.cell_of_place_[m[k]] = run.first_cell + c;
    }
    size_t nearest = 0;  // index into m of the place nearest each cell's centre, by s
    for (int64_t c = 0; c < run.num_cells; ++c) {
      const double centre = (c + 0.5) * cell;
      while (nearest + 1 < m.size() &&
             std::abs(s[nearest + 1] - centre) <= std::abs(s[nearest] - centre)) {
        ++nearest;
      }
      Cell out;
      out.run = static_cast<int32_t>(r);
      out.s = centre;
      out.representative = m[nearest];
      const radar::Pose2D& p = places[m[nearest]].pose;
      out.x = has_poses ? p.x : 0.0;
      out.y = has_poses ? p.y : centre;
      // Heading of travel from the places around the centre (not the scan's yaw: a run
      // may be driven in reverse gear, and yaw is optional).
      const size_t lo = nearest > 0 ? nearest - 1 : 0, hi = std::min(m.size() - 1, nearest + 1);
      const radar::Pose2D &a = places[m[lo]].pose, &b = places[m[hi]].pose;
      out.heading = has_poses && (a.x != b.x || a.y != b.y) ? Wrap(std::atan2(b.y - a.y, b.x - a.x))
                                                           : p.yaw;
      t.cells_.push_back(out);
      std::vector<int64_t> chosen;
      const std::vector<int64_t>& ks = in_cell[c];
      const int limit = options.max_places_per_cell;
      if (ks.empty()) {
        chosen.push_back(m[nearest]);
      } else if (static_cast<int>(ks.size()) <= limit) {
        for (int64_t k : ks) chosen.push_back(m[k]);
      } else {
        // A long stop: evenly spaced places stand for the cell, bounding its cost.
        for (int j = 0; j < limit; ++j) chosen.push_back(m[ks[j * ks.size() / limit]]);
      }
      std::sort(chosen.begin(), chosen.end());
      t.cell_places_.push_back(std::move(chosen));
    }
    t.runs_.push_back(run);
  }

  // Chord headings and the route's curvature histogram.
  t.chord_heading_.assign(t.cells_.size(), 0.0);
  t.curvature_histogram_.assign(kCurvatureBins, 0.0);
  double counted = 0;
  for (const Run& run : t.runs_) {
    const int64_t first = run.first_cell, last = run.first_cell + run.num_cells - 1;
    for (int64_t c = first; c <= last; ++c) {
      const int64_t a = std::max(first, c - 1), b = std::min(last, c + 1);
      const Cell &p = t.cells_[a], &q = t.cells_[b];
      t.chord_heading_[c] = run.has_poses && a != b && (p.x != q.x || p.y != q.y)
                                ? Wrap(std::atan2(q.y - p.y, q.x - p.x))
                                : t.cells_[c].heading;
    }
    for (int64_t c = first; c < last; ++c) {
      const double kappa = Wrap(t.chord_heading_[c + 1] - t.chord_heading_[c]) / cell;
      const int bin = std::clamp(
          static_cast<int>(std::lround(kappa / kCurvatureBinWidth)) + kCurvatureBins / 2, 0,
          kCurvatureBins - 1);
      t.curvature_histogram_[bin] += 1;
      counted += 1;
    }
  }
  if (counted > 0) {
    for (double& h : t.curvature_histogram_) h /= counted;
  } else {
    t.curvature_histogram_[kCurvatureBins / 2] = 1;  // one-cell runs: straight
  }

  // Spatial hash over cell positions, then twins: near in space, but another run or far
  // along the same run (its own neighbours are the motion model's business).
  const double bucket = options.twin_radius_m;
  t.grid_.reserve(t.cells_.size());
  for (int64_t c = 0; c < t.num_cells(); ++c) {
    const Cell& x = t.cells_[c];
    t.grid_.push_back({t.BucketKey(static_cast<int64_t>(std::floor(x.x / bucket)),
                                   static_cast<int64_t>(std::floor(x.y / bucket))),
                       c});
  }
  std::sort(t.grid_.begin(), t.grid_.end());
  t.twins_.assign(t.cells_.size(), {});
  for (int64_t c = 0; c < t.num_cells(); ++c) {
    const Cell& x = t.cells_[c];
    std::vector<std::pair<double, int64_t>> found;
    for (int64_t o : t.CellsNear(x.x, x.y, options.twin_radius_m)) {
      const Cell& y = t.cells_[o];
      if (o == c) continue;
      if (y.run == x.run && std::abs(y.s - x.s) <= 3 * options.twin_radius_m) continue;
      found.push_back({t.CellDistance(c, o), o});
    }
    std::sort(found.begin(), found.end());
    if (found.size() > 4) found.resize(4);
    for (const auto& [d, o] : found) t.twins_[c].push_back(o);
  }
  return t;
}

bool RouteTrack::InRun(int64_t c, int64_t step) const {
  const Run& r = runs_[cells_[c].run];
  const int64_t to = c + step;
  return to >= r.first_cell && to < r.first_cell + r.num_cells;
}

double RouteTrack::HeadingChange(int64_t a, int64_t b) const {
  return Wrap(chord_heading_[b] - chord_heading_[a]);
}

double RouteTrack::CellDistance(int64_t a, int64_t b) const {
  return std::hypot(cells_[a].x - cells_[b].x, cells_[a].y - cells_[b].y);
}

std::vector<int64_t> RouteTrack::CellsNear(double x, double y, double radius_m) const {
  std::vector<int64_t> out;
  const double bucket = options_.twin_radius_m;
  const int64_t span = static_cast<int64_t>(std::ceil(radius_m / bucket));
  const int64_t bx = static_cast<int64_t>(std::floor(x / bucket));
  const int64_t by = static_cast<int64_t>(std::floor(y / bucket));
  for (int64_t i = bx - span; i <= bx + span; ++i) {
    for (int64_t j = by - span; j <= by + span; ++j) {
      const int64_t key = BucketKey(i, j);
      auto it = std::lower_bound(grid_.begin(), grid_.end(), std::pair<int64_t, int64_t>{key, -1});
      for (; it != grid_.end() && it->first == key; ++it) {
        const Cell& c = cells_[it->second];
        if (std::hypot(c.x - x, c.y - y) <= radius_m) out.push_back(it->second);
      }
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace radarplace::sequence
