#include "lib/train/batch_sampler.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <random>
#include <tuple>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "lib/common/unit_interval.h"
#include "lib/train/look_alikes.h"

namespace radarplace::train {

absl::StatusOr<Strategy> ParseStrategy(const std::string& name) {
  if (name == "vR") return Strategy::kVR;
  if (name == "vT") return Strategy::kVT;
  if (name == "vTR") return Strategy::kVTR;
  if (name == "vTR2") return Strategy::kVTR2;
  return absl::InvalidArgumentError(
      absl::StrCat("strategy: expected vR, vT, vTR or vTR2, got '", name, "'"));
}

const char* StrategyName(Strategy strategy) {
  switch (strategy) {
    case Strategy::kVR: return "vR";
    case Strategy::kVT: return "vT";
    case Strategy::kVTR: return "vTR";
    case Strategy::kVTR2: return "vTR2";
  }
  return "?";
}

absl::StatusOr<CrossDrivePositives> CrossDriveFromForays(const std::vector<radar::Foray>& forays,
                                                         const std::vector<std::string>& dirs,
                                                         double radius_m, double share,
                                                         bool optional, std::string* off_because) {
  CrossDrivePositives cross;
  cross.radius_m = radius_m;
  cross.share = share;
  if (!cross.enabled()) return cross;
  std::map<std::string, int> areas;
  for (size_t f = 0; f < forays.size(); ++f) {
    if (!forays[f].has_ground_truth()) {
      if (!optional) {
        return absl::InvalidArgumentError(absl::StrCat(
            "cross-drive positives need ground-truth poses: ", dirs[f], " has none"));
      }
      if (off_because != nullptr) {
        *off_because = absl::StrCat(
            "cross-drive positives off: ", dirs[f],
            " has no ground-truth poses; positives come from each drive's own time order");
      }
      CrossDrivePositives off;
      off.share = share;
      return off;
    }
    cross.poses.push_back(forays[f].poses());
    std::error_code ec;
    auto dir = std::filesystem::weakly_canonical(dirs[f], ec);
    if (ec) dir = dirs[f];
    const std::string parent = dir.parent_path().string();
    cross.area.push_back(areas.emplace(parent, static_cast<int>(areas.size())).first->second);
  }
  return cross;
}

absl::StatusOr<BatchSampler> BatchSampler::Create(Strategy strategy, SamplingWindows windows,
                                                  std::vector<std::vector<int64_t>> timestamps_us,
                                                  int num_azimuths, int batch, int max_offset_px,
                                                  bool one_foray_per_batch,
                                                  CrossDrivePositives cross) {
  if (max_offset_px < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("offset: expected >= 0 pixels, got ", max_offset_px));
  }
  if (!(windows.d_min_s > 0) || !(windows.d_max_s >= windows.d_min_s)) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "windows: expected 0 < d_min <= d_max, got d_min=%g s, d_max=%g s", windows.d_min_s,
        windows.d_max_s));
  }
  if (batch < 2) {
    return absl::InvalidArgumentError(absl::StrCat("batch: expected >= 2 instances, got ", batch));
  }
  if (num_azimuths < 1) {
    return absl::InvalidArgumentError(absl::StrCat("num_azimuths: expected >= 1, got ", num_azimuths));
  }
  if (timestamps_us.empty()) return absl::InvalidArgumentError("no training foray given");
  for (size_t f = 0; f < timestamps_us.size(); ++f) {
    const auto& t = timestamps_us[f];
    for (size_t i = 1; i < t.size(); ++i) {
      if (t[i] <= t[i - 1]) {
        return absl::InvalidArgumentError(absl::StrCat(
            "foray ", f, ": timestamps not strictly increasing at scan ", i));
      }
    }
  }
  if (cross.enabled()) {
    if (!(cross.radius_m <= 100)) {
      return absl::InvalidArgumentError(absl::StrCat(
          "cross-drive radius: expected 0 to 100 metres, got ", cross.radius_m));
    }
    if (!(cross.share > 0 && cross.share <= 1)) {
      return absl::InvalidArgumentError(
          absl::StrCat("cross-drive share: expected (0, 1], got ", cross.share));
    }
    if (!(cross.negative_separation_m >= 0)) {
      return absl::InvalidArgumentError(absl::StrCat(
          "cross-drive negative separation: expected >= 0 metres, got ",
          cross.negative_separation_m));
    }
    if (cross.poses.size() != timestamps_us.size() || cross.area.size() != timestamps_us.size()) {
      return absl::InvalidArgumentError(absl::StrCat(
          "cross-drive positives: expected poses and an area for each of the ",
          timestamps_us.size(), " forays, got ", cross.poses.size(), " and ", cross.area.size()));
    }
    for (size_t f = 0; f < timestamps_us.size(); ++f) {
      if (cross.poses[f].size() != timestamps_us[f].size()) {
        return absl::InvalidArgumentError(absl::StrCat(
            "cross-drive positives need a pose per scan: foray ", f, " has ",
            cross.poses[f].size(), " poses for ", timestamps_us[f].size(),
            " scans (no ground truth?)"));
      }
    }
  }
  BatchSampler s;
  s.cross_ = std::move(cross);
  s.strategy_ = strategy;
  s.windows_ = windows;
  s.timestamps_us_ = std::move(timestamps_us);
  s.num_azimuths_ = num_azimuths;
  s.batch_ = batch;
  s.max_offset_px_ = max_offset_px;
  s.one_foray_per_batch_ = one_foray_per_batch;
  for (int f = 0; f < static_cast<int>(s.timestamps_us_.size()); ++f) {
    for (int i = 0; i < static_cast<int>(s.timestamps_us_[f].size()); ++i) {
      bool ok = true;
      if (s.UsesVideo()) {
        const auto w = s.PositiveWindow(f, i);
        ok = w.first < w.second;
      }
      if (ok && strategy == Strategy::kVTR2) ok = !s.PartnerCandidates(f, i).empty();
      if (ok) s.anchors_.emplace_back(f, i);
    }
    const int end = static_cast<int>(s.anchors_.size());
    s.foray_anchors_.emplace_back(s.foray_anchors_.empty() ? 0 : s.foray_anchors_.back().second, end);
  }
  s.IndexCrossDrive();
  if (s.anchors_.empty()) {
    std::vector<std::string> durations;
    for (const auto& t : s.timestamps_us_) {
      durations.push_back(t.empty() ? "empty"
                                    : absl::StrFormat("%d scans over %.2f s", t.size(),
                                                      (t.back() - t.front()) * 1e-6));
    }
    std::string need = "at least one scan";
    if (strategy == Strategy::kVT || strategy == Strategy::kVTR) {
      need = absl::StrFormat("a scan with a later scan at most d_min=%g s after it",
                             windows.d_min_s);
    } else if (strategy == Strategy::kVTR2) {
      need = absl::StrFormat(
          "a scan with a later scan within d_min=%g s and a partner %g..%g s away (itself "
          "with a later scan within %g s)",
          windows.d_min_s, windows.d_min_s, windows.d_max_s, windows.d_min_s);
    }
    return absl::InvalidArgumentError(absl::StrCat(
        "forays too short for strategy ", StrategyName(strategy), ": it needs ", need,
        "; got ", absl::StrJoin(durations, ", ")));
  }
  return s;
}

std::pair<int, int> BatchSampler::PositiveWindow(int foray, int scan) const {
  const auto& t = timestamps_us_[foray];
  const int64_t limit = t[scan] + std::llround(windows_.d_min_s * 1e6);
  const int last = static_cast<int>(std::upper_bound(t.begin() + scan, t.end(), limit) - t.begin());
  return {scan + 1, std::max(scan + 1, last)};
}

std::vector<int> BatchSampler::PartnerCandidates(int foray, int scan) const {
  const auto& t = timestamps_us_[foray];
  const int64_t lo = std::llround(windows_.d_min_s * 1e6);
  const int64_t hi = std::llround(windows_.d_max_s * 1e6);
  std::vector<int> out;
  // Earlier partners: t_j ∈ [t_i − hi, t_i − lo]; later: [t_i + lo, t_i + hi].
  for (int sign : {-1, 1}) {
    const int64_t a = sign < 0 ? t[scan] - hi : t[scan] + lo;
    const int64_t b = sign < 0 ? t[scan] - lo : t[scan] + hi;
    auto first = std::lower_bound(t.begin(), t.end(), a);
    auto last = std::upper_bound(t.begin(), t.end(), b);
    for (auto it = first; it < last; ++it) {
      const int j = static_cast<int>(it - t.begin());
      const auto w = PositiveWindow(foray, j);
      if (j != scan && w.first < w.second) out.push_back(j);
    }
  }
  return out;
}

int64_t BatchSampler::CrossDriveCell(double v) const {
  return static_cast<int64_t>(std::floor(v / cross_.radius_m));
}

void BatchSampler::IndexCrossDrive() {
  if (!cross_.enabled()) return;
  // Scans binned in r × r cells per area: a scan's candidates lie in its 3 × 3 cells.
  // Candidates are found when sampled, not stored: with dozens of forays over one city
  // (the Oxford set) a stored list per scan would take hundreds of MB.
  for (int f = 0; f < static_cast<int>(cross_.poses.size()); ++f) {
    for (int i = 0; i < static_cast<int>(cross_.poses[f].size()); ++i) {
      const auto& p = cross_.poses[f][i];
      cells_[{cross_.area[f], CrossDriveCell(p.x), CrossDriveCell(p.y)}].emplace_back(f, i);
    }
  }
  for (const auto& [f, i] : anchors_) cross_anchor_count_ += !CrossDriveCandidates(f, i).empty();
}

std::vector<ImageSpec> BatchSampler::CrossDriveCandidates(int foray, int scan) const {
  std::vector<ImageSpec> out;
  if (!cross_.enabled()) return out;
  const auto& a = cross_.poses[foray][scan];
  for (int64_t cx = CrossDriveCell(a.x) - 1; cx <= CrossDriveCell(a.x) + 1; ++cx) {
    for (int64_t cy = CrossDriveCell(a.y) - 1; cy <= CrossDriveCell(a.y) + 1; ++cy) {
      auto it = cells_.find({cross_.area[foray], cx, cy});
      if (it == cells_.end()) continue;
      for (const auto& [g, j] : it->second) {
        if (g == foray) continue;
        const auto& b = cross_.poses[g][j];
        if (std::hypot(b.x - a.x, b.y - a.y) > cross_.radius_m) continue;
        // Content at world bearing β sits at azimuth β − yaw: rolling scan j by
        // (yaw_j − yaw_i) rows' worth puts it where scan i has it.
        const double turn = std::remainder(b.yaw - a.yaw, 2 * M_PI);
        const int roll = static_cast<int>(std::lround(turn / (2 * M_PI) * num_azimuths_));
        out.push_back(ImageSpec{g, j, roll, 0, 0});
      }
    }
  }
  return out;
}

absl::Status BatchSampler::SetLookAlikes(std::vector<std::vector<int>> per_anchor, double share) {
  if (auto s = CheckLookAlikeShare(share); !s.ok()) return s;
  if (share > 0 && !cross_.enabled()) {
    return absl::InvalidArgumentError(
        "look-alike negatives need the forays' ground-truth poses (cross-drive positives on), "
        "so that a batch's instances are kept apart in space");
  }
  if (per_anchor.size() != anchors_.size()) {
    return absl::InvalidArgumentError(absl::StrCat("look-alikes: expected a list for each of the ",
                                                   anchors_.size(), " anchors, got ",
                                                   per_anchor.size()));
  }
  for (size_t a = 0; a < per_anchor.size(); ++a) {
    for (int b : per_anchor[a]) {
      if (b < 0 || b >= static_cast<int>(anchors_.size()) || b == static_cast<int>(a)) {
        return absl::InvalidArgumentError(absl::StrCat("look-alikes of anchor ", a,
                                                       ": index ", b, " is not another anchor"));
      }
    }
  }
  look_alikes_ = std::move(per_anchor);
  look_alike_share_ = share;
  return absl::OkStatus();
}

bool BatchSampler::TooClose(const ImageSpec& a, const ImageSpec& b) const {
  if (a.foray == b.foray &&
      std::llabs(timestamps_us_[a.foray][a.scan] - timestamps_us_[b.foray][b.scan]) <
          std::llround(windows_.d_min_s * 1e6)) {
    return true;
  }
  if (!cross_.enabled() || cross_.area[a.foray] != cross_.area[b.foray]) return false;
  const auto& p = cross_.poses[a.foray][a.scan];
  const auto& q = cross_.poses[b.foray][b.scan];
  return std::hypot(p.x - q.x, p.y - q.y) < cross_.negative_separation_m;
}

BatchPlan BatchSampler::Sample(uint64_t seed) const {
  std::mt19937_64 rng(seed);
  auto uniform = [&rng](int n) { return static_cast<int>(rng() % static_cast<uint64_t>(n)); };
  BatchPlan plan;
  std::vector<ImageSpec> chosen;

  // Where instances are drawn from: every anchor, or one foray's (chosen by an anchor).
  int lo = 0, hi = static_cast<int>(anchors_.size());
  if (one_foray_per_batch_) {
    std::tie(lo, hi) = foray_anchors_[anchors_[uniform(hi)].first];
  }
  // A random instance, kept ≥ d_min from those already chosen in its foray and, with
  // cross-drive positives, apart in space from every chosen one (32 tries).
  auto clashes = [&](const ImageSpec& candidate) {
    for (const auto& c : chosen) {
      if (TooClose(c, candidate)) return true;
    }
    return false;
  };
  // Returns the anchor index drawn.
  auto draw_anchor = [&]() {
    int pick = lo + uniform(hi - lo);
    for (int attempt = 0; attempt < 32; ++attempt) {
      if (!clashes(ImageSpec{anchors_[pick].first, anchors_[pick].second, 0})) break;
      pick = lo + uniform(hi - lo);
    }
    return pick;
  };
  auto draw_instance = [&]() {
    const auto& pick = anchors_[draw_anchor()];
    return ImageSpec{pick.first, pick.second, 0};
  };
  // The positive of an instance under the strategy (vTR2 uses vTR's).
  auto positive_of = [&](const ImageSpec& x) {
    ImageSpec p = x;
    const auto other_drives = CrossDriveCandidates(x.foray, x.scan);
    if (!other_drives.empty() &&
        UnitInterval(rng()) < cross_.share) {
      p = other_drives[uniform(static_cast<int>(other_drives.size()))];
    } else if (UsesVideo()) {
      const auto w = PositiveWindow(x.foray, x.scan);
      p.scan = w.first + uniform(w.second - w.first);
    }
    if (UsesRoll()) p.roll = uniform(num_azimuths_);
    if (max_offset_px_ > 0) {
      p.dx = uniform(2 * max_offset_px_ + 1) - max_offset_px_;
      p.dy = uniform(2 * max_offset_px_ + 1) - max_offset_px_;
    }
    return p;
  };
  auto add = [&](const ImageSpec& x) {
    chosen.push_back(x);
    plan.anchors.push_back(x);
    plan.positives.push_back(positive_of(x));
  };

  if (strategy_ == Strategy::kVTR2) {
    while (static_cast<int>(plan.anchors.size()) + 2 <= batch_) {
      const ImageSpec x = draw_instance();
      const auto partners = PartnerCandidates(x.foray, x.scan);
      add(x);
      add(ImageSpec{x.foray, partners[uniform(static_cast<int>(partners.size()))], 0});
    }
  }
  // Look-alikes ride along with random instances until their share of the batch is
  // drawn; a look-alike that would sit too near a chosen instance is skipped.
  int look_alike_quota =
      look_alikes_.empty() ? 0 : static_cast<int>(std::lround(look_alike_share_ * batch_));
  while (static_cast<int>(plan.anchors.size()) < batch_) {
    if (look_alike_quota == 0) {
      add(draw_instance());
      continue;
    }
    const int a = draw_anchor();
    add(ImageSpec{anchors_[a].first, anchors_[a].second, 0});
    std::vector<int> alike = look_alikes_[a];
    std::shuffle(alike.begin(), alike.end(), rng);
    int taken = 0;
    for (int b : alike) {
      if (look_alike_quota == 0 || taken == kLookAlikesPerInstance ||
          static_cast<int>(plan.anchors.size()) == batch_) {
        break;
      }
      const ImageSpec y{anchors_[b].first, anchors_[b].second, 0};
      if (clashes(y)) continue;
      add(y);
      ++taken;
      --look_alike_quota;
    }
  }
  return plan;
}

}  // namespace radarplace::train
