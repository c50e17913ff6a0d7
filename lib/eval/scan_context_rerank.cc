#include "lib/eval/scan_context_rerank.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "absl/strings/str_cat.h"
#include "lib/common/parallel_for.h"

namespace radarplace::eval {

absl::Status RerankWithScanContext(const std::vector<baseline::ScanContext>& queries,
                                   const std::vector<baseline::ScanContext>& map,
                                   const ScanContextRerankOptions& options,
                                   std::vector<float>* distances) {
  const size_t nq = queries.size(), nm = map.size();
  if (distances->size() != nq * nm) {
    return absl::InvalidArgumentError(absl::StrCat("Scan Context re-ranking: the matrix has ",
                                                   distances->size(), " entries, expected ", nq,
                                                   " queries × ", nm, " map scans"));
  }
  if (options.candidates < 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("Scan Context re-ranking: candidates must be >= 1, got ", options.candidates));
  }
  if (!(options.weight >= 0) || !std::isfinite(options.weight)) {
    return absl::InvalidArgumentError(
        absl::StrCat("Scan Context re-ranking: weight must be >= 0, got ", options.weight));
  }
  const size_t k = std::min<size_t>(static_cast<size_t>(options.candidates), nm);
  const double outside =
      baseline::ScanContextRerankedDistance(1, baseline::kMaxScanContextDistance, options.weight);
  return ParallelFor(static_cast<int64_t>(nq), options.threads, [&](int64_t q) {
    float* row = distances->data() + q * nm;
    std::vector<size_t> order(nm);
    std::iota(order.begin(), order.end(), size_t{0});
    std::partial_sort(order.begin(), order.begin() + k, order.end(),
                      [row](size_t a, size_t b) { return row[a] < row[b]; });
    std::vector<float> inside(k);
    for (size_t c = 0; c < k; ++c) {
      const float sc = baseline::ScanContextDistance(queries[q], map[order[c]]).distance;
      inside[c] = static_cast<float>(
          baseline::ScanContextRerankedDistance(row[order[c]], sc, options.weight));
    }
    for (size_t j = 0; j < nm; ++j) row[j] = static_cast<float>(row[j] * outside);
    for (size_t c = 0; c < k; ++c) row[order[c]] = inside[c];
    return absl::OkStatus();
  });
}

}  // namespace radarplace::eval
