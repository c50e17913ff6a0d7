#include "lib/eval/miss_detection.h"

#include <algorithm>
#include <limits>

namespace radarplace::eval {

std::optional<double> MissDetectionAuroc(const std::vector<float>& score,
                                         const std::vector<QueryOutcome>& outcomes) {
  if (score.size() != outcomes.size()) return std::nullopt;
  // Mann–Whitney: sort the counted queries by score, give tied runs their mean rank, and
  // the misses' rank sum gives the share of (miss, hit) pairs the score orders right.
  std::vector<size_t> counted;
  for (size_t q = 0; q < outcomes.size(); ++q) {
    if (outcomes[q].outcome != RecallAtOneOutcome::kNotCounted) counted.push_back(q);
  }
  std::sort(counted.begin(), counted.end(),
            [&](size_t a, size_t b) { return score[a] < score[b]; });
  double miss_rank_sum = 0;
  int64_t misses = 0;
  for (size_t i = 0; i < counted.size();) {
    size_t j = i;
    while (j < counted.size() && score[counted[j]] == score[counted[i]]) ++j;
    const double mean_rank = 0.5 * (double(i + 1) + double(j));  // ranks i+1 .. j
    for (size_t k = i; k < j; ++k) {
      if (IsMiss(outcomes[counted[k]].outcome)) {
        miss_rank_sum += mean_rank;
        ++misses;
      }
    }
    i = j;
  }
  const int64_t hits = static_cast<int64_t>(counted.size()) - misses;
  if (misses == 0 || hits == 0) return std::nullopt;
  const double u = miss_rank_sum - 0.5 * double(misses) * double(misses + 1);
  return u / (double(misses) * double(hits));
}

std::vector<float> AnswerDistances(const MatrixInput& input,
                                   const std::vector<QueryOutcome>& outcomes) {
  std::vector<float> d(outcomes.size(), std::numeric_limits<float>::infinity());
  const int64_t nm = input.num_map();
  for (size_t q = 0; q < outcomes.size(); ++q) {
    if (outcomes[q].answer >= 0) d[q] = input.distances[q * nm + outcomes[q].answer];
  }
  return d;
}

}  // namespace radarplace::eval
