#include "lib/train/held_out_validation.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "absl/strings/str_cat.h"
#include "lib/radar/foray.h"

namespace radarplace::train {
namespace {

// Poses bucketed on a grid of the boundary's size: a point's neighbours within the
// boundary lie in its own cell or the eight around it.
class PoseGrid {
 public:
  explicit PoseGrid(const std::vector<radar::Pose2D>& poses) {
    for (const auto& p : poses) cells_[Key(Cell(p.x), Cell(p.y))].push_back(p);
  }
  bool AnyWithin(const radar::Pose2D& q, double r) const {
    const int64_t cx = Cell(q.x), cy = Cell(q.y);
    for (int64_t dx = -1; dx <= 1; ++dx) {
      for (int64_t dy = -1; dy <= 1; ++dy) {
        auto it = cells_.find(Key(cx + dx, cy + dy));
        if (it == cells_.end()) continue;
        for (const auto& p : it->second) {
          if (std::hypot(p.x - q.x, p.y - q.y) <= r) return true;
        }
      }
    }
    return false;
  }

 private:
  static int64_t Cell(double v) { return static_cast<int64_t>(std::floor(v / kHeldOutBoundaryM)); }
  static uint64_t Key(int64_t cx, int64_t cy) {
    return (static_cast<uint64_t>(cx) << 32) ^ static_cast<uint32_t>(cy);
  }
  std::unordered_map<uint64_t, std::vector<radar::Pose2D>> cells_;
};

}  // namespace

absl::StatusOr<std::optional<HeldOutValidation>> ChooseHeldOutValidation(
    const std::vector<std::string>& train_forays, std::string* why_not) {
  struct Candidate {
    std::string dir;
    std::vector<radar::Pose2D> poses;
  };
  std::vector<Candidate> with_poses;
  for (const auto& dir : train_forays) {
    auto foray = radar::Foray::Open(dir);
    if (!foray.ok()) return foray.status();
    if (foray->has_ground_truth()) with_poses.push_back({dir, foray->poses()});
  }
  if (static_cast<int>(with_poses.size()) < kHeldOutMinForays) {
    *why_not = absl::StrCat(with_poses.size(), " of the ", train_forays.size(),
                            " training forays have ground truth; holding one out needs ",
                            kHeldOutMinForays);
    return std::nullopt;
  }
  std::vector<PoseGrid> grids;
  for (const auto& c : with_poses) grids.emplace_back(c.poses);
  const size_t n = with_poses.size();
  // near[q][m]: scans of q within the boundary of one of m's poses.
  std::vector<std::vector<int64_t>> near(n, std::vector<int64_t>(n, 0));
  size_t best_q = 0, best_m = 1;
  for (size_t q = 0; q < n; ++q) {
    for (size_t m = 0; m < n; ++m) {
      if (m == q) continue;
      for (const auto& p : with_poses[q].poses) {
        near[q][m] += grids[m].AnyWithin(p, kHeldOutBoundaryM) ? 1 : 0;
      }
      // On a tie a later query wins; within one query the earlier map keeps it.
      if (near[q][m] > near[best_q][best_m] || (near[q][m] == near[best_q][best_m] && q > best_q)) {
        best_q = q;
        best_m = m;
      }
    }
  }
  const Candidate& query = with_poses[best_q];
  if (near[best_q][best_m] < kHeldOutMinNearScans) {
    *why_not = absl::StrCat("no training foray has ", kHeldOutMinNearScans, " of its scans within ",
                            kHeldOutBoundaryM, " m of another's; the most: ", near[best_q][best_m],
                            " of the ", query.poses.size(), " scans of ", query.dir, " near ",
                            with_poses[best_m].dir);
    return std::nullopt;
  }
  HeldOutValidation chosen;
  chosen.query = query.dir;
  chosen.query_scans = static_cast<int64_t>(query.poses.size());
  chosen.maps.push_back({with_poses[best_m].dir, near[best_q][best_m]});
  std::vector<size_t> others;
  for (size_t m = 0; m < n; ++m) {
    if (m != best_q && m != best_m && near[best_q][m] >= kHeldOutMinExtraScans) others.push_back(m);
  }
  std::stable_sort(others.begin(), others.end(),
                   [&](size_t a, size_t b) { return near[best_q][a] > near[best_q][b]; });
  for (size_t m : others) {
    if (static_cast<int>(chosen.maps.size()) >= kHeldOutMaxMaps) break;
    chosen.maps.push_back({with_poses[m].dir, near[best_q][m]});
  }
  return chosen;
}

}  // namespace radarplace::train
