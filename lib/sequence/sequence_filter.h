// A per-trajectory Bayes filter over a route's places: a vehicle's scans are a path
// along the route, not a bag of independent queries (docs/sequence.md).
//
// State: (cell of the route track, direction along the teach run: with or against)
// plus one "off the route" state. The belief is a sparse set of hypotheses plus a
// uniform background over every state, so that a kidnapped vehicle or one coming back
// onto the route can appear anywhere without the filter touching every cell per scan.
//
// Per scan (Step):
//   predict  hypotheses move by the distance driven since the previous scan (odometry
//            when given, else a speed range mixed with the speed the filter itself has
//            tracked), blurred by position noise; mass may flip direction (U-turns;
//            more when the yaw change is large), turn onto a twin's run at a junction
//            (weighed by the yaw change), leave the route, or jump anywhere;
//   score    the scorer gives distances to the places under the hypotheses, to the
//            observation model's reference places and, when the filter is not tracking
//            or every `global_every` scans or when the hypotheses stop explaining the
//            scans, a global top-k (the global search);
//   update   each state is weighted by the calibrated likelihood ratio of its cell's
//            best distance (twins share it), off-route by 1; scored cells are promoted
//            out of the background.
// Cost per scan with a confident belief depends on the hypotheses, not on the route
// length (except the periodic global search, which the scorer answers). Memory per
// filter: at most max_hypotheses × 16 bytes of belief plus a few hundred bytes; the
// track and model are shared between filters.
//
// Determinism: the same route, options and inputs give bit-identical estimates; so does
// SaveState/RestoreState at any point of a stream.
//
// Thread-safety: a SequenceFilter is thread-compatible (one stream, one thread at a
// time); the RouteTrack it shares is immutable.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "lib/radar/ground_truth.h"
#include "lib/sequence/observation_model.h"
#include "lib/sequence/route_track.h"

namespace radarplace::sequence {

struct FilterOptions {
  // Motion without odometry: speeds in [min_speed_mps, max_speed_mps].
  double min_speed_mps = 0.0;
  double max_speed_mps = 25.0;
  // Share of the motion that follows the speed tracked over the last `speed_window_s`
  // (±speed_margin of it) once the filter tracks; the rest is the full range.
  double tracked_speed_share = 0.7;
  double speed_window_s = 2.0;
  double speed_margin = 0.3;
  // Odometry noise: σ = odometry_sigma_m + odometry_sigma_share × distance.
  double odometry_sigma_m = 0.3;
  double odometry_sigma_share = 0.1;
  double max_odometry_speed_mps = 70.0;  // larger odometry is refused as bad input
  // Odometry the server estimated from the scans themselves (radar odometry): its own
  // noise, and only this share of the motion follows it; the rest is the motion model
  // without odometry, so a scan pair that fooled the estimator cannot strand the belief.
  double estimated_odometry_sigma_m = 0.3;
  double estimated_odometry_sigma_share = 0.1;
  double estimated_odometry_share = 0.9;
  double position_sigma_m = 1.0;         // blur per scan (teach/query lateral offsets)
  // A yaw change (measured or from radar odometry) weighs each move by how well the
  // track's own heading change along it agrees: N(yaw − track change; yaw_sigma_rad),
  // with yaw_outlier_share spread over ±yaw_outlier_range_rad, against the same for a
  // move anywhere on the route (its curvature histogram). A vehicle that turns at a
  // junction leaves the hypotheses that drive straight on.
  double yaw_sigma_rad = 0.04;
  double yaw_outlier_share = 0.1;
  double yaw_outlier_range_rad = 0.5;
  // Junctions: with a yaw change, this share of a hypothesis at a cell with twins (a
  // crossing of two teach runs, or of a run with itself) moves on along each twin's
  // run instead, in either direction, weighed by the same yaw evidence as a move along
  // its own run. A vehicle that turns onto the crossing road takes its belief along;
  // one that drives straight on leaves that share behind. Without a yaw change nothing
  // tells a turn from going straight on, and the mass stays on its run.
  double junction_share = 0.2;
  // Event rates per second of stream time.
  double flip_rate_hz = 0.02;    // U-turns
  double leave_rate_hz = 0.02;   // route → off the route
  double return_rate_hz = 0.2;   // off the route → anywhere on it
  double kidnap_rate_hz = 0.01;  // route → anywhere on it
  double off_route_prior = 0.1;  // belief off the route at the first scan
  // Exponent on the likelihood ratios: consecutive scans are not independent evidence.
  // Lower resists aliased stretches longer; higher re-finds a kidnapped vehicle sooner
  // (0.3 missed the 10-scan re-find of the stream tests, docs/sequence.md).
  double evidence_weight = 0.4;
  // Turns: a scan taken while the vehicle turns faces the route at a heading that the
  // query search does not try (mid-U-turn, it is side-on to the road), so its distances
  // say little about where the vehicle is, and a place that happens to look alike could
  // capture the belief. With a yaw change, the evidence weight is scaled by
  // 1 / (1 + (yaw rate / turn_rate_rad_s)²): half at this rate, and the belief coasts on
  // its motion model through the turn. 0 = off.
  double turn_rate_rad_s = 0.5;
  int global_candidates = 25;  // k of the global search
  int global_every = 8;        // scans between global searches while tracking
  int max_scored_cells = 192;  // local scoring budget per scan
  int max_hypotheses = 4096;
  double prune_mass = 1e-7;    // hypotheses lighter than this return to the background
  // confidence = belief within this of the estimate: the Recall@1 boundary, so that
  // confidence is the chance the estimate counts as right.
  double confidence_radius_m = 25.0;
  double tracking_confidence = 0.5;   // state kTracking at or above this confidence
  double reset_after_s = 30.0;        // a longer gap between scans restarts the belief
};

enum class Direction { kWith, kAgainst };  // along the teach run, or against it
enum class TrackState { kTracking, kLost, kOffRoute };
const char* DirectionName(Direction d);    // "with", "against"
const char* TrackStateName(TrackState s);  // "tracking", "lost", "off_route"

// One scan of a stream. `odometry_m` is the distance driven since the previous scan,
// `yaw_change_rad` the heading change since then; both optional. `odometry_estimated`
// marks them as estimated from the scans (radar odometry) rather than measured by the
// vehicle.
struct ScanInput {
  std::string route_id;
  int64_t timestamp_us = 0;
  std::optional<double> odometry_m;
  std::optional<double> yaw_change_rad;
  bool odometry_estimated = false;
};

struct ScoredPlace {
  int64_t place = 0;
  float distance = 0;  // smaller = more similar (the ranking in use: KL or cosine)
};

// The current scan's distances to places of the route, for one Step. Implementations
// answer from a search index (a server) or a precomputed matrix row (evaluation).
class PlaceScorer {
 public:
  virtual ~PlaceScorer() = default;
  // The k nearest places, nearest first (may return fewer).
  virtual absl::StatusOr<std::vector<ScoredPlace>> Nearest(int k) = 0;
  // Distances to `places` (ascending ids), same order; non-finite = not comparable.
  virtual absl::Status Score(const std::vector<int64_t>& places, std::vector<float>* out) = 0;
};

struct Estimate {
  int64_t sequence = 0;    // scans stepped so far, this one excluded
  int64_t place = 0;       // the most likely place (index in the route)
  radar::Pose2D pose;      // that place's position; yaw turned by π when kAgainst
  Direction direction = Direction::kWith;
  double confidence = 0;   // belief within confidence_radius_m of `place`, in [0, 1]
  double off_route = 0;    // belief in the off-route state, in [0, 1]
  TrackState state = TrackState::kLost;
  bool global_search = false;  // whether this scan ran the global search
  int scored_places = 0;       // places whose distance this scan asked for
  // The scan's estimated odometry was implausible (see Step) and the belief moved by
  // the scan's timestamp instead.
  bool odometry_dropped = false;
};

class SequenceFilter {
 public:
  // Errors: options out of range (naming the field), an empty route_id, a null track.
  static absl::StatusOr<SequenceFilter> Create(std::shared_ptr<const RouteTrack> track,
                                               ObservationModel model, std::string route_id,
                                               const FilterOptions& options = {});

  // Advances the belief by one scan. Bad input (INVALID_ARGUMENT naming the field:
  // timestamps not increasing, odometry not finite / negative / faster than
  // max_odometry_speed_mps, yaw change not finite or beyond ±2π; FAILED_PRECONDITION for
  // another route_id) and scorer errors leave the belief exactly as it was. Estimated
  // odometry (odometry_estimated) faster than max_speed_mps is not an error: the scan
  // moves by its timestamp instead.
  absl::StatusOr<Estimate> Step(const ScanInput& scan, PlaceScorer& scorer);

  // Back to the state before the first scan.
  void Reset();

  // The belief and stream position as bytes, and back. RestoreState refuses bytes of
  // another route, track size or format (DATA_LOSS / FAILED_PRECONDITION, naming why)
  // and then leaves the filter unchanged.
  std::string SaveState() const;
  absl::Status RestoreState(std::string_view bytes);

  size_t num_hypotheses() const { return belief_.sparse.size(); }
  // Bytes this filter holds beyond the shared track and model.
  size_t MemoryBytes() const;
  const std::string& route_id() const { return route_id_; }
  const RouteTrack& track() const { return *track_; }
  const ObservationModel& model() const { return model_; }

 private:
  struct Hypothesis {
    int64_t state;  // cell·2 + direction
    double mass;
  };
  struct Belief {
    std::vector<Hypothesis> sparse;  // ascending state
    double background = 0;  // spread evenly over all 2·num_cells states
    double off_route = 0;
  };
  struct SpeedSample {
    int64_t timestamp_us;
    int64_t cell;
    int32_t direction;
  };

  SequenceFilter(std::shared_ptr<const RouteTrack> track, ObservationModel model,
                 std::string route_id, const FilterOptions& options);
  absl::Status Validate(const ScanInput& scan) const;
  Belief Prior() const;
  void Predict(const ScanInput& scan, double dt, Belief* belief) const;
  std::vector<double> MotionKernel(const ScanInput& scan, double dt, int64_t* first_shift) const;
  std::optional<double> TrackedSpeed() const;
  // The evidence ratio of a move whose track heading change is `track_change` given the
  // scan's yaw change, against a move anywhere (`reference`, YawReference's value).
  double YawRatio(double yaw, double track_change, double reference) const;
  double YawLikelihood(double yaw, double track_change) const;
  double YawReference(double yaw, double distance_m) const;

  std::shared_ptr<const RouteTrack> track_;
  ObservationModel model_;
  std::string route_id_;
  FilterOptions options_;
  // Stream state (what SaveState keeps).
  Belief belief_;
  bool started_ = false;
  int64_t last_timestamp_us_ = 0;
  int64_t sequence_ = 0;
  int scans_since_global_ = 0;
  bool search_next_ = false;
  bool tracking_ = false;
  std::vector<SpeedSample> speed_track_;
};

}  // namespace radarplace::sequence
