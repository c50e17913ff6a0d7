#include "lib/baseline/scan_context.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <numeric>
#include <thread>

#include "absl/strings/str_cat.h"

namespace radarplace::baseline {

absl::StatusOr<ScanContext> MakeScanContext(const radar::PolarScan& scan,
                                            const ScanContextOptions& options) {
  if (auto s = scan.Validate(); !s.ok()) return s;
  const int R = options.rings, S = options.sectors;
  if (R < 1 || S < 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("scan context: rings and sectors must be ≥ 1, got ", R, " × ", S));
  }
  const int A = scan.num_azimuths();
  int bins = scan.num_bins;
  if (options.max_range_m > 0) {
    bins = std::min(bins, static_cast<int>(options.max_range_m / scan.range_resolution_m));
  }
  if (A < S || bins < R) {
    return absl::InvalidArgumentError(absl::StrCat(
        "scan context: scan has ", A, " azimuths and ", bins, " bins in range; need at least ",
        S, " and ", R));
  }
  ScanContext sc;
  sc.rings = R;
  sc.sectors = S;
  std::vector<double> sum(static_cast<size_t>(R) * S, 0.0);
  std::vector<int64_t> count(sum.size(), 0);
  std::vector<int> ring_of(bins);
  for (int b = 0; b < bins; ++b) ring_of[b] = static_cast<int>(int64_t(b) * R / bins);
  for (int a = 0; a < A; ++a) {
    const int s = static_cast<int>(int64_t(a) * S / A);
    const uint8_t* row = scan.row(a);
    for (int b = 0; b < bins; ++b) {
      const size_t cell = size_t(ring_of[b]) * S + s;
      sum[cell] += row[b];
      ++count[cell];
    }
  }
  sc.cells.resize(sum.size());
  for (size_t c = 0; c < sum.size(); ++c) {
    sc.cells[c] = static_cast<float>(sum[c] / (255.0 * std::max<int64_t>(1, count[c])));
  }
  sc.ring_key.assign(R, 0.0f);
  for (int r = 0; r < R; ++r) {
    double s = 0;
    for (int j = 0; j < S; ++j) s += sc.cells[size_t(r) * S + j];
    sc.ring_key[r] = static_cast<float>(s / S);
  }
  sc.unit_columns.assign(static_cast<size_t>(S) * R, 0.0f);
  sc.column_valid.assign(S, 0);
  for (int j = 0; j < S; ++j) {
    double nn = 0;
    for (int r = 0; r < R; ++r) nn += double(sc.cells[size_t(r) * S + j]) * sc.cells[size_t(r) * S + j];
    if (nn <= 0) continue;
    sc.column_valid[j] = 1;
    const double inv = 1.0 / std::sqrt(nn);
    for (int r = 0; r < R; ++r) {
      sc.unit_columns[size_t(j) * R + r] = static_cast<float>(sc.cells[size_t(r) * S + j] * inv);
    }
  }
  return sc;
}

AlignedDistance ScanContextDistance(const ScanContext& query, const ScanContext& candidate) {
  AlignedDistance best;
  const int R = query.rings, S = query.sectors;
  if (R != candidate.rings || S != candidate.sectors || R == 0 || S == 0) return best;
  double best_similarity = -std::numeric_limits<double>::infinity();
  for (int s = 0; s < S; ++s) {
    double sum = 0;
    int valid = 0;
    for (int j = 0; j < S; ++j) {
      int c = j - s;
      if (c < 0) c += S;
      if (!query.column_valid[j] || !candidate.column_valid[c]) continue;
      const float* qa = query.unit_columns.data() + size_t(j) * R;
      const float* cb = candidate.unit_columns.data() + size_t(c) * R;
      float dot = 0;
      for (int r = 0; r < R; ++r) dot += qa[r] * cb[r];
      sum += dot;
      ++valid;
    }
    if (valid == 0) continue;
    const double similarity = sum / valid;
    if (similarity > best_similarity) {
      best_similarity = similarity;
      best.shift = s;
    }
  }
  if (std::isfinite(best_similarity)) best.distance = static_cast<float>(1.0 - best_similarity);
  return best;
}

float RingKeyDistance(const ScanContext& a, const ScanContext& b) {
  if (a.ring_key.size() != b.ring_key.size()) return std::numeric_limits<float>::infinity();
  double s = 0;
  for (size_t r = 0; r < a.ring_key.size(); ++r) {
    const double d = double(a.ring_key[r]) - b.ring_key[r];
    s += d * d;
  }
  return static_cast<float>(std::sqrt(s));
}

std::vector<float> ScanContextMatrix(const std::vector<ScanContext>& queries,
                                     const std::vector<ScanContext>& map,
                                     const ScanContextOptions& options) {
  const size_t nq = queries.size(), nm = map.size();
  std::vector<float> out(nq * nm, std::numeric_limits<float>::infinity());
  const size_t k = options.num_candidates <= 0
                       ? nm
                       : std::min<size_t>(static_cast<size_t>(options.num_candidates), nm);
  std::atomic<size_t> next{0};
  auto worker = [&] {
    std::vector<std::pair<float, size_t>> keyed(nm);
    for (size_t i = next++; i < nq; i = next++) {
      for (size_t j = 0; j < nm; ++j) keyed[j] = {RingKeyDistance(queries[i], map[j]), j};
      if (k < nm) std::nth_element(keyed.begin(), keyed.begin() + k, keyed.end());
      for (size_t c = 0; c < k; ++c) {
        const size_t j = keyed[c].second;
        out[i * nm + j] = ScanContextDistance(queries[i], map[j]).distance;
      }
    }
  };
  int threads = options.threads > 0 ? options.threads
                                    : static_cast<int>(std::thread::hardware_concurrency());
  threads = std::max(1, std::min<int>(threads, static_cast<int>(std::max<size_t>(1, nq))));
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  return out;
}

}  // namespace radarplace::baseline
