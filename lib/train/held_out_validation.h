// A validation pair for a run that was given none: one of the training forays held out
// of training as the validation query, scored against another training foray that
// covers its places as the map. Torch-free.
//
// A user with a few drives of their own and no second city has no held-out pair, and a
// run without one keeps its last step whatever it scores. Held out this way, a new drive
// is localised against a taught one, the teach-and-repeat case the map service serves,
// so the kept step (and, in `radarplace train`, the starting weights when no step beats
// them) is chosen by what a vehicle there would see. The map foray stays in training:
// only the query is unseen, and the score measures new drives of known roads, not
// another town. The drive held out is the one whose places another drive covers best,
// so training loses the least ground it would not see anyway.
//
// Pure apart from reading the forays' indexes and ground truth; thread-compatible.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"

namespace radarplace::train {

struct HeldOutMap {
  std::string dir;          // a training foray, kept in training
  int64_t near_scans = 0;   // the query's scans within kHeldOutBoundaryM of one of its poses
};

struct HeldOutValidation {
  std::string query;  // removed from training
  int64_t query_scans = 0;
  // The maps it is scored against, one validation pair each, pooled: the one covering
  // it best first, then the others that cover at least kHeldOutMinExtraScans of it, at
  // most kHeldOutMaxMaps in all. A second drive often passes the query's roads the
  // other way, and its pair is what puts reversed queries into the score.
  std::vector<HeldOutMap> maps;
};

// At least this many forays with ground truth, so that two still train.
inline constexpr int kHeldOutMinForays = 3;
// Scans of the query that must lie within the boundary of the map for its Recall@1 to
// be worth choosing by (a score of a handful of queries moves by tens of points).
inline constexpr int64_t kHeldOutMinNearScans = 50;
inline constexpr double kHeldOutBoundaryM = 25.0;  // validation's Recall@1 boundary
inline constexpr int64_t kHeldOutMinExtraScans = 20;
inline constexpr int kHeldOutMaxMaps = 3;  // each map costs an embedding pass per validation

// Over the forays of `train_forays` with ground truth, the pair (query, map) with the
// most of the query's scans within the boundary of one of the map's poses; on a tie the
// later query, then the earlier map. Further maps of that query follow, by coverage
// (ties: the earlier). When none qualifies (too few forays with ground
// truth, or no pair with kHeldOutMinNearScans) it returns std::nullopt and sets
// `*why_not` to the reason. Errors: a foray that does not open (naming it).
absl::StatusOr<std::optional<HeldOutValidation>> ChooseHeldOutValidation(
    const std::vector<std::string>& train_forays, std::string* why_not);

}  // namespace radarplace::train
