#include "lib/eval/sequence_eval.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <memory>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace radarplace::eval {
namespace {

// One query's row of a dense query×map matrix, answering as a search index would.
class MatrixRowScorer : public sequence::PlaceScorer {
 public:
  MatrixRowScorer(const float* row, int64_t num_map) : row_(row), n_(num_map) {}
  absl::StatusOr<std::vector<sequence::ScoredPlace>> Nearest(int k) override {
    std::vector<int64_t> ids;
    ids.reserve(n_);
    for (int64_t j = 0; j < n_; ++j) {
      if (std::isfinite(row_[j])) ids.push_back(j);
    }
    const size_t m = std::min<size_t>(ids.size(), static_cast<size_t>(std::max(0, k)));
    std::partial_sort(ids.begin(), ids.begin() + m, ids.end(), [&](int64_t a, int64_t b) {
      return row_[a] != row_[b] ? row_[a] < row_[b] : a < b;
    });
    std::vector<sequence::ScoredPlace> out;
    for (size_t i = 0; i < m; ++i) out.push_back({ids[i], row_[ids[i]]});
    return out;
  }
  absl::Status Score(const std::vector<int64_t>& places, std::vector<float>* out) override {
    out->resize(places.size());
    for (size_t i = 0; i < places.size(); ++i) {
      if (places[i] < 0 || places[i] >= n_) {
        return absl::OutOfRangeError(absl::StrCat("place ", places[i], " outside 0..", n_ - 1));
      }
      (*out)[i] = row_[places[i]];
    }
    return absl::OkStatus();
  }

 private:
  const float* row_;
  int64_t n_;
};

double Wrap(double a) { return std::remainder(a, 2 * M_PI); }

MethodResult SkeletonFrom(const MethodResult& base, const std::string& name,
                          const std::string& method) {
  MethodResult r;
  r.name = name;
  r.method = method;
  r.map_dir = base.map_dir;
  r.query_dir = base.query_dir;
  r.map_timestamps = base.map_timestamps;
  r.query_timestamps = base.query_timestamps;
  r.map_poses = base.map_poses;
  r.query_poses = base.query_poses;
  return r;
}

}  // namespace

sequence::TeachScorer EmbeddingTeachScorer(const ForayEmbeddings& map, place::Metric metric,
                                           float variance_floor,
                                           const std::vector<float>* map_variance) {
  return [&map, metric, variance_floor, map_variance](int64_t anchor,
                                                      const std::vector<int64_t>& places,
                                                      std::vector<float>* out) -> absl::Status {
    place::EmbeddingView v = map.View(metric);
    if (map_variance != nullptr && v.variance != nullptr) v.variance = map_variance->data();
    if (anchor < 0 || anchor >= v.rows) {
      return absl::OutOfRangeError(absl::StrCat("teach place ", anchor, " outside 0..", v.rows - 1));
    }
    const int d = v.dim;
    auto at = [&](const float* base, int64_t row) { return base ? base + row * d : nullptr; };
    out->resize(places.size());
    for (size_t i = 0; i < places.size(); ++i) {
      if (places[i] < 0 || places[i] >= v.rows) {
        return absl::OutOfRangeError(absl::StrCat("teach place ", places[i], " outside 0..", v.rows - 1));
      }
      (*out)[i] = place::PairDistance(metric, at(v.mean, anchor), at(v.variance, anchor),
                                      at(v.mean, places[i]), at(v.variance, places[i]), d,
                                      variance_floor);
    }
    return absl::OkStatus();
  };
}

absl::StatusOr<SequenceResult> EvaluateSequence(const MethodResult& single,
                                                const sequence::TeachScorer& teach,
                                                const SequenceEvalOptions& options,
                                                const EvalOptions& eval_options) {
  const auto t0 = std::chrono::steady_clock::now();
  const int64_t nq = static_cast<int64_t>(single.query_poses.size());
  const int64_t nm = static_cast<int64_t>(single.map_poses.size());
  if (static_cast<int64_t>(single.distances.size()) != nq * nm ||
      static_cast<int64_t>(single.query_timestamps.size()) != nq ||
      static_cast<int64_t>(single.map_timestamps.size()) != nm) {
    return absl::InvalidArgumentError("sequence evaluation: the single-scan result is incomplete");
  }
  std::vector<sequence::TrackPlace> places(nm);
  for (int64_t j = 0; j < nm; ++j) {
    places[j] = {"map", single.map_timestamps[j], single.map_poses[j]};
  }
  auto track = sequence::RouteTrack::Build(places, options.track);
  if (!track.ok()) return track.status();
  auto shared = std::make_shared<const sequence::RouteTrack>(std::move(*track));
  auto model = sequence::CalibrateObservation(*shared, teach, options.observation);
  if (!model.ok()) return model.status();
  auto filter = sequence::SequenceFilter::Create(shared, *model, "eval", options.filter);
  if (!filter.ok()) return filter.status();

  SequenceResult out;
  out.model = *model;
  out.result = SkeletonFrom(single, single.name + "+seq", single.method + "+sequence");
  out.result.distances.assign(single.distances.size(), 1.0f);
  SequenceSummary& s = out.summary;
  s.accept_confidence = options.accept_confidence;
  const double boundary = eval_options.recall_at_n_boundary_m;
  double scored = 0;
  for (int64_t i = 0; i < nq; ++i) {
    const float* row = single.distances.data() + i * nm;
    MatrixRowScorer scorer(row, nm);
    sequence::ScanInput in;
    in.route_id = "eval";
    in.timestamp_us = single.query_timestamps[i];
    if (options.odometry_from_ground_truth && i > 0) {
      in.odometry_m = radar::PlanarDistance(single.query_poses[i], single.query_poses[i - 1]);
      in.yaw_change_rad = Wrap(single.query_poses[i].yaw - single.query_poses[i - 1].yaw);
    } else if (static_cast<size_t>(i) < options.scan_odometry.size() &&
               options.scan_odometry[i].has_value()) {
      in.odometry_m = options.scan_odometry[i]->distance_m;
      in.yaw_change_rad = options.scan_odometry[i]->yaw_change_rad;
      in.odometry_estimated = true;
    }
    auto e = filter->Step(in, scorer);
    if (!e.ok()) {
      return absl::Status(e.status().code(),
                          absl::StrCat("query scan ", i, ": ", e.status().message()));
    }
    SequenceStep step{*e, radar::PlanarDistance(single.map_poses[e->place], single.query_poses[i])};
    // The matrix row: the estimate first, then the single-scan order.
    float worst = 0;
    for (int64_t j = 0; j < nm; ++j) {
      if (std::isfinite(row[j])) worst = std::max(worst, std::abs(row[j]));
    }
    float* out_row = out.result.distances.data() + i * nm;
    for (int64_t j = 0; j < nm; ++j) {
      out_row[j] = std::isfinite(row[j]) && worst > 0
                       ? 1.0f + 0.5f * (1.0f + row[j] / worst)  // (1, 2]: after any estimate
                       : 2.0f;
    }
    // The estimate names a location, not one scan: map places within the confidence
    // radius of it (other runs, the other direction of a road driven both ways) follow
    // it, nearest first, before any place the filter does not believe in.
    const float top = static_cast<float>(1.0 - e->confidence);
    const double radius = options.filter.confidence_radius_m;
    for (int64_t j = 0; j < nm; ++j) {
      const double gap = radar::PlanarDistance(single.map_poses[j], single.map_poses[e->place]);
      if (j != e->place && gap <= radius) {
        out_row[j] = top + static_cast<float>(1e-4 + 1e-3 * gap / radius);
      }
    }
    out_row[e->place] = top;
    ++s.scans;
    scored += e->scored_places;
    s.global_searches += e->global_search ? 1 : 0;
    switch (e->state) {
      case sequence::TrackState::kTracking: ++s.tracking; break;
      case sequence::TrackState::kLost: ++s.lost; break;
      case sequence::TrackState::kOffRoute: ++s.off_route; break;
    }
    if (e->state == sequence::TrackState::kTracking && e->confidence >= options.accept_confidence) {
      ++s.accepted;
      if (step.error_m <= boundary) ++s.accepted_correct;
    }
    out.steps.push_back(step);
  }
  s.mean_scored_places = s.scans ? scored / s.scans : 0;
  MethodResult& r = out.result;
  r.notes = single.notes;
  r.notes.push_back(absl::StrFormat(
      "sequence filter: %lld cells of %.1f m; observation log-odds %.3f %+.3f·ln(d/d_ref) from "
      "%d near / %d far teach pairs; %s",
      static_cast<long long>(shared->num_cells()), options.track.cell_m, model->alpha,
      model->beta, model->positives, model->negatives,
      options.odometry_from_ground_truth ? "odometry from ground truth"
      : options.scan_odometry.empty()    ? "no odometry (timestamps only)"
                                         : "radar odometry from the query's scans"));
  r.notes.push_back(absl::StrFormat(
      "sequence acceptance at confidence >= %.2f: %.1f%% of scans accepted, precision %.2f%% "
      "(within %.0f m); states tracking %lld / lost %lld / off-route %lld; global searches %lld; "
      "%.1f places scored per scan on average",
      s.accept_confidence, 100 * s.acceptance(), 100 * s.precision(), boundary,
      static_cast<long long>(s.tracking), static_cast<long long>(s.lost),
      static_cast<long long>(s.off_route), static_cast<long long>(s.global_searches),
      s.mean_scored_places));
  r.evaluation = Evaluate(r.input(), eval_options);
  r.seconds = single.seconds +
              std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

absl::StatusOr<MethodResult> EvaluateSeqSlam(const MethodResult& base,
                                             const sequence::SeqSlamOptions& options,
                                             const EvalOptions& eval_options) {
  const auto t0 = std::chrono::steady_clock::now();
  MethodResult r = SkeletonFrom(base, "SeqSLAM(" + base.name + ")", "seqslam+" + base.method);
  if (absl::Status s = sequence::SeqSlamMatrix(base.distances,
                                               static_cast<int64_t>(base.query_poses.size()),
                                               static_cast<int64_t>(base.map_poses.size()),
                                               options, &r.distances);
      !s.ok()) {
    return s;
  }
  r.notes = base.notes;
  r.notes.push_back(absl::StrFormat(
      "SeqSLAM over %s: window %d query scans, contrast window ±%d map scans, velocities %.2f..%.2f "
      "step %.2f map scans per query scan%s",
      base.method, options.window, options.contrast_window, options.min_velocity,
      options.max_velocity, options.velocity_step, options.both_directions ? ", both directions" : ""));
  r.evaluation = Evaluate(r.input(), eval_options);
  r.seconds = base.seconds +
              std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

absl::Status WriteSequenceCsv(const SequenceResult& r, const std::string& path) {
  std::ofstream f(path);
  if (!f) return absl::UnavailableError(absl::StrCat(path, ": cannot write"));
  f << "query_timestamp,place,map_timestamp,confidence,off_route,state,direction,global_search,"
       "scored_places,error_m\n";
  for (size_t i = 0; i < r.steps.size(); ++i) {
    const sequence::Estimate& e = r.steps[i].estimate;
    f << r.result.query_timestamps[i] << ',' << e.place << ',' << r.result.map_timestamps[e.place]
      << ',' << absl::StrFormat("%.6f,%.6f", e.confidence, e.off_route) << ','
      << sequence::TrackStateName(e.state) << ',' << sequence::DirectionName(e.direction) << ','
      << (e.global_search ? 1 : 0) << ',' << e.scored_places << ','
      << absl::StrFormat("%.2f", r.steps[i].error_m) << '\n';
  }
  f.close();
  if (!f) return absl::DataLossError(absl::StrCat(path, ": write failed"));
  return absl::OkStatus();
}

}  // namespace radarplace::eval
