// The geometry a sequence filter moves along: every teach run of a route cut into cells
// of equal arc length, so that "the vehicle drove d metres" is a shift by d / cell_m
// cells whatever the scan rate or the stops of the teach run were.
//
// Arc length s of a place is the path length along its run's poses (places of a run in
// time order). A run whose poses are all the same (unknown: zeros) is laid out in time
// at `nominal_speed_mps` instead. Cell k of a run covers s in [k·cell_m, (k+1)·cell_m);
// a cell no place falls in (a gap in the teach run) borrows the nearest place by s.
//
// Multi-run routes: places of different runs at the same spot are one location. Each
// cell lists its twins, the cells of other runs (or of a far part of its own run, where
// a run passes a spot twice) within `twin_radius_m`; the filter shares observations
// between twins and counts their belief as one location.
//
// Thread-safety: immutable after Build; all methods are const and thread-safe.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "lib/radar/ground_truth.h"

namespace radarplace::sequence {

// What the track needs of one taught place (its index is its position in the list).
struct TrackPlace {
  std::string run;
  int64_t timestamp_us = 0;
  radar::Pose2D pose;
};

struct TrackOptions {
  double cell_m = 2.0;               // arc length per cell
  double twin_radius_m = 4.0;        // cells closer than this are the same location
  double nominal_speed_mps = 8.0;    // lays out runs without poses
  int max_places_per_cell = 8;       // places scored per cell (evenly spaced in time)
};

class RouteTrack {
 public:
  struct Cell {
    int32_t run = 0;           // index into runs()
    double s = 0;              // arc length of the cell's centre within its run, metres
    double x = 0, y = 0;       // position of the cell's representative place
    double heading = 0;        // direction of travel of the teach run here, radians
    int64_t representative = 0;  // the place nearest the cell's centre by s
  };
  struct Run {
    std::string name;
    int64_t first_cell = 0;  // cells [first_cell, first_cell + num_cells)
    int64_t num_cells = 0;
    bool has_poses = true;
  };

  // Errors: no places, a non-finite pose or options out of range (naming the field).
  static absl::StatusOr<RouteTrack> Build(const std::vector<TrackPlace>& places,
                                          const TrackOptions& options = {});

  const TrackOptions& options() const { return options_; }
  int64_t num_places() const { return static_cast<int64_t>(cell_of_place_.size()); }
  int64_t num_cells() const { return static_cast<int64_t>(cells_.size()); }
  const std::vector<Run>& runs() const { return runs_; }
  const Cell& cell(int64_t c) const { return cells_[c]; }
  int64_t cell_of_place(int64_t place) const { return cell_of_place_[place]; }
  const radar::Pose2D& place_pose(int64_t place) const { return place_poses_[place]; }
  // Up to max_places_per_cell places of cell c (its representative when it has none).
  const std::vector<int64_t>& places_in_cell(int64_t c) const { return cell_places_[c]; }
  // Cells of the same location elsewhere on the route (nearest first, at most 4).
  const std::vector<int64_t>& twins(int64_t c) const { return twins_[c]; }
  // Whether c + step stays inside c's run.
  bool InRun(int64_t c, int64_t step) const;
  // Heading of the chord from cell c−1 to cell c+1 of c's run (from c to its one
  // neighbour at a run's ends): a smoother direction of travel than `heading`, for
  // heading changes between cells.
  double chord_heading(int64_t c) const { return chord_heading_[c]; }
  // Heading change from cell a to cell b of the same run along the chords, wrapped.
  double HeadingChange(int64_t a, int64_t b) const;
  // The route's curvature (radians per metre between consecutive cells of a run) as
  // shares of kCurvatureBins bins of kCurvatureBinWidth centred on 0 (the ends take
  // whatever lies beyond): what heading changes a vehicle anywhere on the route would
  // see, the reference a measured yaw change is weighed against.
  static constexpr int kCurvatureBins = 41;
  static constexpr double kCurvatureBinWidth = 0.01;
  const std::vector<double>& curvature_histogram() const { return curvature_histogram_; }
  // Planar distance between two cells' positions.
  double CellDistance(int64_t a, int64_t b) const;
  // Every cell within `radius_m` of (x, y), ascending id (a spatial-hash query whose
  // cost grows with the cells near the point, not with the route).
  std::vector<int64_t> CellsNear(double x, double y, double radius_m) const;

 private:
  TrackOptions options_;
  std::vector<Run> runs_;
  std::vector<Cell> cells_;
  std::vector<int64_t> cell_of_place_;
  std::vector<radar::Pose2D> place_poses_;
  std::vector<std::vector<int64_t>> cell_places_;
  std::vector<std::vector<int64_t>> twins_;
  std::vector<double> chord_heading_;
  std::vector<double> curvature_histogram_;
  // Spatial hash: bucket key → cells, buckets of twin_radius_m.
  std::vector<std::pair<int64_t, int64_t>> grid_;  // (key, cell), sorted
  int64_t BucketKey(int64_t bx, int64_t by) const;
};

}  // namespace radarplace::sequence
