// A synthetic route and distance model for the sequence tests: places every 2.25 m
// along a winding road, and distances that grow with the metric gap between the query
// and a place plus deterministic per-pair noise (so single scans are often wrong, and
// far places sometimes look near: perceptual aliasing).
#pragma once

#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "lib/sequence/observation_model.h"
#include "lib/sequence/route_track.h"
#include "lib/sequence/sequence_filter.h"

namespace radarplace::sequence::testing {

inline radar::Pose2D RoadAt(double s, double lateral = 0) {
  // x along the road, y winding; the normal is close to +y for these gentle bends.
  const double y = 20.0 * std::sin(s / 80.0);
  const double dy = 20.0 / 80.0 * std::cos(s / 80.0);
  const double yaw = std::atan2(dy, 1.0);
  return {s - lateral * std::sin(yaw), y + lateral * std::cos(yaw), yaw};
}

inline std::vector<TrackPlace> MakeRoute(int places, const std::string& run = "teach",
                                         double spacing = 2.25, double lateral = 0,
                                         bool reversed = false, int64_t t0 = 1'000'000'000) {
  std::vector<TrackPlace> out;
  for (int i = 0; i < places; ++i) {
    const double s = reversed ? (places - 1 - i) * spacing : i * spacing;
    radar::Pose2D p = RoadAt(s, lateral);
    if (reversed) p.yaw = std::remainder(p.yaw + M_PI, 2 * M_PI);
    out.push_back({run, t0 + int64_t{250000} * i, p});
  }
  return out;
}

// Uniform in [-1, 1] from a pair of integers (splitmix64).
inline double PairNoise(uint64_t a, uint64_t b) {
  uint64_t z = a * 0x9E3779B97F4A7C15ull + b + 0x632BE59BD9B4E5ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  z ^= z >> 31;
  return static_cast<double>(z >> 11) / static_cast<double>(1ull << 53) * 2.0 - 1.0;
}

// Distance between a scan at `q` and a place at `p`: ~0.35 at the same spot, ~1 beyond
// 20 m, ± `noise`; one pair in fifty looks 0.5 nearer than it is (aliasing).
inline float ModelDistance(const radar::Pose2D& q, const radar::Pose2D& p, uint64_t qid,
                           uint64_t pid, double noise) {
  const double r = std::hypot(q.x - p.x, q.y - p.y);
  const double near = std::exp(-r * r / (2 * 7.0 * 7.0));
  const double alias = PairNoise(qid ^ 0x5555, pid) > 0.96 ? 0.5 : 0.0;
  return static_cast<float>(std::max(0.01, 1.0 - 0.65 * near - alias + noise * PairNoise(qid, pid)));
}

// Scores one query scan at `where` against every place (a search over all of them).
class SyntheticScorer : public PlaceScorer {
 public:
  SyntheticScorer(const std::vector<TrackPlace>* places, radar::Pose2D where, uint64_t qid,
                  double noise)
      : places_(places), where_(where), qid_(qid), noise_(noise) {}
  absl::StatusOr<std::vector<ScoredPlace>> Nearest(int k) override {
    ++nearest_calls;
    std::vector<ScoredPlace> all;
    for (size_t j = 0; j < places_->size(); ++j) all.push_back({int64_t(j), Distance(j)});
    const size_t m = std::min<size_t>(all.size(), k);
    std::partial_sort(all.begin(), all.begin() + m, all.end(), [](auto& a, auto& b) {
      return a.distance != b.distance ? a.distance < b.distance : a.place < b.place;
    });
    all.resize(m);
    return all;
  }
  absl::Status Score(const std::vector<int64_t>& ids, std::vector<float>* out) override {
    scored += ids.size();
    out->clear();
    for (int64_t j : ids) out->push_back(Distance(j));
    return absl::OkStatus();
  }
  float Distance(size_t j) const {
    return ModelDistance(where_, (*places_)[j].pose, qid_, j, noise_);
  }
  int nearest_calls = 0;
  size_t scored = 0;

 private:
  const std::vector<TrackPlace>* places_;
  radar::Pose2D where_;
  uint64_t qid_;
  double noise_;
};

// Teach scans against each other: the same model, noise keyed by place pairs.
inline TeachScorer SyntheticTeach(const std::vector<TrackPlace>* places, double noise) {
  return [places, noise](int64_t a, const std::vector<int64_t>& ids, std::vector<float>* out) {
    out->clear();
    for (int64_t j : ids) {
      out->push_back(ModelDistance((*places)[a].pose, (*places)[j].pose, 1'000'000 + a, j, noise));
    }
    return absl::OkStatus();
  };
}

struct Fixture {
  std::vector<TrackPlace> places;
  std::shared_ptr<const RouteTrack> track;
  ObservationModel model;
};

inline Fixture MakeFixture(std::vector<TrackPlace> places, double noise = 0.12) {
  Fixture f;
  f.places = std::move(places);
  f.track = std::make_shared<const RouteTrack>(*RouteTrack::Build(f.places));
  f.model = *CalibrateObservation(*f.track, SyntheticTeach(&f.places, noise));
  return f;
}

// One scan of a scripted stream: where the vehicle truly is, and what it reports.
struct StreamScan {
  radar::Pose2D truth;
  ScanInput input;
  bool on_route = true;
};

// A stream driving from arc length s0 at `speed` m/s (negative: against the teach
// direction) for `scans` scans 0.25 s apart, 1.5 m beside the teach line.
inline std::vector<StreamScan> Drive(double s0, double speed, int scans, int64_t t0_us,
                                     bool odometry = false) {
  std::vector<StreamScan> out;
  for (int k = 0; k < scans; ++k) {
    StreamScan s;
    const double at = s0 + speed * 0.25 * k;
    s.truth = RoadAt(at, 1.5);
    if (speed < 0) s.truth.yaw = std::remainder(s.truth.yaw + M_PI, 2 * M_PI);
    s.input.route_id = "r";
    s.input.timestamp_us = t0_us + int64_t{250000} * k;
    if (odometry && k > 0) s.input.odometry_m = std::abs(speed) * 0.25;
    out.push_back(s);
  }
  return out;
}

inline double ErrorM(const Fixture& f, const Estimate& e, const radar::Pose2D& truth) {
  const radar::Pose2D& p = f.places[e.place].pose;
  return std::hypot(p.x - truth.x, p.y - truth.y);
}

}  // namespace radarplace::sequence::testing
