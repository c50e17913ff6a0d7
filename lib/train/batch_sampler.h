// The paper's batch strategies: which scans and rotations make up the
// 2m images of one training batch. Torch-free; sampling works on timestamps only.
//
//   vR    x̂_i = R(x_i, r)                    spin augmenting
//   vT    x̂_i = x_{i+k}, 0 < Δt ≤ d_min       video sampling, no rotation
//   vTR   x̂_i = R(x_{i+k}, r)                video + spin
//   vTR2  half the instances random, each with a partner x_j at d_min ≤ |Δt| ≤ d_max
//         (a near but distinct place: a hard negative); every instance gets its own
//         vTR positive.
// r is uniform over all A azimuth rows. With a positive offset bound k (an addition to
// the paper's strategies, for tolerance to a lane's lateral offset), every positive is
// also shifted by (dx, dy) pixels, each uniform in [−k, k], on the Cartesian image. Windows are in seconds of scan time, so a
// stopped vehicle or a dropped scan does not change what counts as "near in time".
// Random instances of one batch are kept at least d_min apart in time within a foray
// where possible, so two instances are rarely views of the same moment.
//
// Cross-drive positives (an addition to the paper, off by default) use the forays'
// poses: a share of the positives is a scan of *another* foray of the same area whose
// pose lies within a radius of the anchor's, rolled by the heading difference so that
// both views face the same way (a Cartesian trunk keeps its layout). Temporal
// positives share everything one drive fixes (gain, vegetation, parked cars, passing
// traffic, the lane); these differ in all of it, as a map and a query do. Instances of
// a batch are then also kept apart in space, so a place two drives pass is not its
// own negative.
//
// Thread-safe: Sample() is const and deterministic in its seed.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "lib/radar/foray.h"
#include "lib/radar/ground_truth.h"

namespace radarplace::train {

enum class Strategy { kVR, kVT, kVTR, kVTR2 };
absl::StatusOr<Strategy> ParseStrategy(const std::string& name);
const char* StrategyName(Strategy strategy);

struct SamplingWindows {
  double d_min_s = 2.0;
  double d_max_s = 6.0;
};

// One image of a batch: scan `scan` of foray `foray`, rolled by `roll` azimuth rows,
// then shifted by (dx, dy) Cartesian pixels (columns, rows).
struct ImageSpec {
  int foray = 0;
  int scan = 0;
  int roll = 0;
  int dx = 0;
  int dy = 0;
  bool operator==(const ImageSpec& o) const {
    return foray == o.foray && scan == o.scan && roll == o.roll && dx == o.dx && dy == o.dy;
  }
};

// Positives from other drives (see above). Forays of one area share a pose frame.
struct CrossDrivePositives {
  double radius_m = 0;   // 0: off (the paper's sampling); else a positive's pose within this
  double share = 0.5;    // the share of positives drawn from other drives, where one exists
  double negative_separation_m = 25;  // instances of a batch at least this far apart
  std::vector<std::vector<radar::Pose2D>> poses;  // per foray, one per scan
  std::vector<int> area;                          // per foray
  bool enabled() const { return radius_m > 0; }
};

// The cross-drive settings for training forays opened from `dirs`: their ground-truth
// poses, and one area per parent folder (forays of different cities belong in different
// folders). radius 0: off, nothing read. A foray without ground truth is an error naming
// it, unless `optional`: then the result is off (radius 0) and `*off_because`, when not
// null, says which foray turned it off.
absl::StatusOr<CrossDrivePositives> CrossDriveFromForays(const std::vector<radar::Foray>& forays,
                                                         const std::vector<std::string>& dirs,
                                                         double radius_m, double share,
                                                         bool optional = false,
                                                         std::string* off_because = nullptr);

// Images anchors[i] and positives[i] form instance i's pair; the network sees
// [anchors; positives] (2m rows). For vTR2, instances 2q and 2q+1 are a partner pair.
struct BatchPlan {
  std::vector<ImageSpec> anchors;
  std::vector<ImageSpec> positives;
};

class BatchSampler {
 public:
  // `timestamps_us[f]` are foray f's scan times (strictly increasing). Errors: unknown
  // windows (d_min ≤ 0, d_max < d_min), batch < 2 (vTR2: < 2 as well), no foray, or no
  // scan that can serve as an anchor under the strategy (a foray too short or too sparse
  // for the windows) — the message names the strategy, the windows and the durations.
  // `max_offset_px` ≥ 0 bounds the positives' shifts (0: none, the paper's strategies).
  // `one_foray_per_batch`: every instance of a batch comes from one foray (drawn in
  // proportion to its anchors), so a place that two forays of a city both pass is never
  // a negative of itself (fewer false negatives; the paper draws from all forays).
  // `cross`: errors when enabled with poses or areas missing for a foray (naming it),
  // radius or share out of range.
  static absl::StatusOr<BatchSampler> Create(Strategy strategy, SamplingWindows windows,
                                             std::vector<std::vector<int64_t>> timestamps_us,
                                             int num_azimuths, int batch, int max_offset_px = 0,
                                             bool one_foray_per_batch = false,
                                             CrossDrivePositives cross = {});

  Strategy strategy() const { return strategy_; }
  int batch() const { return batch_; }
  // The plan for one batch; the same seed gives the same plan.
  BatchPlan Sample(uint64_t seed) const;

  // Scans j > i of foray f with 0 < t_j − t_i ≤ d_min: [first, last).
  std::pair<int, int> PositiveWindow(int foray, int scan) const;
  // Scans j of foray f with d_min ≤ |t_j − t_i| ≤ d_max that have a positive window.
  std::vector<int> PartnerCandidates(int foray, int scan) const;
  // Number of (foray, scan) pairs that may start an instance.
  size_t anchor_count() const { return anchors_.size(); }
  // Cross-drive positives of scan `scan` of foray `foray`: other forays' scans of its
  // area within the radius, each with the roll that turns it to the anchor's heading.
  std::vector<ImageSpec> CrossDriveCandidates(int foray, int scan) const;
  // Anchors with at least one cross-drive candidate.
  size_t cross_drive_anchor_count() const { return cross_anchor_count_; }
  const CrossDrivePositives& cross_drive() const { return cross_; }
  // Every (foray, scan) that may start an instance, in the order look-alikes index.
  const std::vector<std::pair<int, int>>& anchors() const { return anchors_; }

  // Look-alike negatives (look_alikes.h): `per_anchor[a]` lists anchors that embed near
  // anchor a although they lie far from it. A share of every batch's instances is then
  // drawn from them: after a random instance, up to kLookAlikesPerInstance of its
  // look-alikes that keep the batch's separations. Needs cross-drive poses (instances
  // must be kept apart in space). A look-alike may come from another foray of the area
  // even with one-foray batches: the separation in space, not the foray, is what keeps
  // a place from being its own negative. Errors: a list per anchor missing, an index out of
  // range, share outside [0, 1), no poses. Call before sampling (not thread-safe).
  static constexpr int kLookAlikesPerInstance = 3;
  absl::Status SetLookAlikes(std::vector<std::vector<int>> per_anchor, double share);
  double look_alike_share() const { return look_alike_share_; }

 private:
  BatchSampler() = default;
  bool UsesVideo() const { return strategy_ != Strategy::kVR; }
  bool UsesRoll() const { return strategy_ != Strategy::kVT; }

  Strategy strategy_ = Strategy::kVR;
  SamplingWindows windows_;
  std::vector<std::vector<int64_t>> timestamps_us_;
  int num_azimuths_ = 400;
  int batch_ = 12;
  int max_offset_px_ = 0;
  bool one_foray_per_batch_ = false;
  std::vector<std::pair<int, int>> anchors_;  // (foray, scan), foray-major
  std::vector<std::pair<int, int>> foray_anchors_;  // per foray: [first, last) in anchors_
  CrossDrivePositives cross_;
  // Cross-drive grid: (area, cell x, cell y) → (foray, scan), cells of the radius' side.
  std::map<std::tuple<int, int64_t, int64_t>, std::vector<std::pair<int, int>>> cells_;
  size_t cross_anchor_count_ = 0;
  std::vector<std::vector<int>> look_alikes_;  // per anchor, anchor indices
  double look_alike_share_ = 0;
  int64_t CrossDriveCell(double v) const;
  void IndexCrossDrive();
  bool TooClose(const ImageSpec& a, const ImageSpec& b) const;
};

}  // namespace radarplace::train
