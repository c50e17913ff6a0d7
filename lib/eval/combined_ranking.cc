#include "lib/eval/combined_ranking.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "absl/strings/str_cat.h"
#include "lib/eval/number_format.h"

namespace radarplace::eval {

double NearestDistanceScale(const std::vector<float>& distances, int64_t num_queries,
                            int64_t num_map) {
  std::vector<float> nearest;
  for (int64_t i = 0; i < num_queries; ++i) {
    float best = std::numeric_limits<float>::infinity();
    for (int64_t j = 0; j < num_map; ++j) {
      const float d = distances[i * num_map + j];
      if (std::isfinite(d)) best = std::min(best, d);
    }
    if (std::isfinite(best)) nearest.push_back(best);
  }
  if (nearest.empty()) return 0;
  std::nth_element(nearest.begin(), nearest.begin() + nearest.size() / 2, nearest.end());
  return nearest[nearest.size() / 2];
}

namespace {

// "all 97.53 / rpt 97.57 / rev 84.40 %" at the evaluation's Recall@N boundary; a
// category without queries reads "–".
std::string RecallAtOneText(const Evaluation& e) {
  std::string out;
  for (Category c : {Category::kAll, Category::kRpt, Category::kRev}) {
    const RecallAtNResult* r = e.RecallN(c);
    absl::StrAppend(&out, out.empty() ? "" : " / ", CategoryName(c), " ",
                    r && r->num_queries > 0 && !r->recall.empty() ? Percent2(r->recall[0])
                                                                  : std::string("–"));
  }
  return out + " %";
}

}  // namespace

absl::Status CombineRankings(const MethodResult& second, double weight,
                             const EvalOptions& options, MethodResult* first) {
  const int64_t nq = static_cast<int64_t>(first->query_poses.size());
  const int64_t nm = static_cast<int64_t>(first->map_poses.size());
  if (first->map_dir != second.map_dir || first->query_dir != second.query_dir ||
      second.query_poses.size() != first->query_poses.size() ||
      second.map_poses.size() != first->map_poses.size() ||
      second.distances.size() != first->distances.size()) {
    return absl::InvalidArgumentError(absl::StrCat(
        "combining rankings: '", first->name, "' is on ", first->query_dir, " × ",
        first->map_dir, " (", nq, " × ", nm, "), '", second.name, "' on ", second.query_dir,
        " × ", second.map_dir, " (", second.query_poses.size(), " × ",
        second.map_poses.size(), ")"));
  }
  if (!(weight >= 0 && weight <= 1)) {
    return absl::InvalidArgumentError(
        absl::StrCat("combining rankings: the weight must be in [0, 1], got ", weight));
  }
  const double sa = NearestDistanceScale(first->distances, nq, nm);
  const double sb = NearestDistanceScale(second.distances, nq, nm);
  for (const auto& [name, scale] : {std::pair{first->name, sa}, std::pair{second.name, sb}}) {
    if (!(scale > 0) || !std::isfinite(scale)) {
      return absl::InvalidArgumentError(absl::StrCat(
          "combining rankings: '", name, "' has no positive finite nearest distance to scale by"));
    }
  }
  for (size_t k = 0; k < first->distances.size(); ++k) {
    const float a = first->distances[k], b = second.distances[k];
    first->distances[k] =
        std::isfinite(a) && std::isfinite(b)
            ? static_cast<float>((1 - weight) * a / sa + weight * b / sb)
            : std::numeric_limits<float>::infinity();
  }
  first->notes.push_back(absl::StrCat("ranking combined with '", second.name, "': (1 − ", weight,
                                      ") · distance / ", sa, " + ", weight, " · its distance / ",
                                      sb, " (each scale the median nearest distance)"));
  // Each method's own Recall@1, which the combined evaluation replaces.
  first->notes.push_back(absl::StrCat("Recall@1 alone: '", first->name, "' ",
                                      RecallAtOneText(first->evaluation), "; '", second.name,
                                      "' ", RecallAtOneText(second.evaluation)));
  first->evaluation = Evaluate(first->input(), options);
  first->seconds += second.seconds;
  return absl::OkStatus();
}

}  // namespace radarplace::eval
