#include "lib/baseline/scan_context.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <numeric>
#include <thread>

#include "absl/strings/str_cat.h"
#include "lib/radar/cartesian.h"

namespace radarplace::baseline {

namespace {

// Ring key, unit columns and column validity from the cells.
void DeriveFromCells(ScanContext* sc) {
  const int R = sc->rings, S = sc->sectors;
  sc->ring_key.assign(R, 0.0f);
  for (int r = 0; r < R; ++r) {
    double s = 0;
    for (int j = 0; j < S; ++j) s += sc->cells[size_t(r) * S + j];
    sc->ring_key[r] = static_cast<float>(s / S);
  }
  sc->unit_columns.assign(static_cast<size_t>(S) * R, 0.0f);
  sc->column_valid.assign(S, 0);
  for (int j = 0; j < S; ++j) {
    double nn = 0;
    for (int r = 0; r < R; ++r) nn += double(sc->cells[size_t(r) * S + j]) * sc->cells[size_t(r) * S + j];
    if (nn <= 0) continue;
    sc->column_valid[j] = 1;
    const double inv = 1.0 / std::sqrt(nn);
    for (int r = 0; r < R; ++r) {
      sc->unit_columns[size_t(j) * R + r] = static_cast<float>(sc->cells[size_t(r) * S + j] * inv);
    }
  }
}

}  // namespace

absl::StatusOr<ScanContext> MakeScanContext(const radar::PolarScan& scan,
                                            const ScanContextOptions& options) {
  if (auto s = scan.Validate(); !s.ok()) return s;
  return MakeScanContext(PolarPower{scan.power.data(), scan.num_azimuths(), scan.num_bins,
                                    scan.range_resolution_m},
                         options);
}

absl::StatusOr<ScanContext> MakeScanContext(const PolarPower& scan,
                                            const ScanContextOptions& options) {
  const int R = options.rings, S = options.sectors;
  if (R < 1 || S < 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("scan context: rings and sectors must be ≥ 1, got ", R, " × ", S));
  }
  if (scan.power == nullptr || scan.azimuths < 1 || scan.bins < 1 ||
      !(scan.range_resolution_m > 0)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "scan context: expected a power grid with azimuths, bins and a resolution > 0, got ",
        scan.azimuths, " × ", scan.bins, " at ", scan.range_resolution_m, " m"));
  }
  const int A = scan.azimuths;
  int bins = scan.bins;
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
  // Ring r is the contiguous bins [first[r], first[r + 1]) (b·R / bins = r), sector s the
  // rows a with a·S / A = s: sums of bytes are exact in integers, and each cell's count is
  // rows × bins.
  std::vector<int> first(R + 1, bins);
  for (int b = bins - 1; b >= 0; --b) first[static_cast<int>(int64_t(b) * R / bins)] = b;
  for (int r = R - 1; r >= 0; --r) first[r] = std::min(first[r], first[r + 1]);
  std::vector<uint64_t> sum(static_cast<size_t>(R) * S, 0);
  std::vector<int64_t> rows(S, 0);
  for (int a = 0; a < A; ++a) {
    const int s = static_cast<int>(int64_t(a) * S / A);
    ++rows[s];
    const uint8_t* row = scan.power + static_cast<size_t>(a) * scan.bins;
    for (int r = 0; r < R; ++r) {
      uint32_t ring_sum = 0;  // ≤ 255 × bins per ring: no overflow below 16 M bins
      for (int b = first[r]; b < first[r + 1]; ++b) ring_sum += row[b];
      sum[size_t(r) * S + s] += ring_sum;
    }
  }
  sc.cells.resize(sum.size());
  for (int r = 0; r < R; ++r) {
    for (int s = 0; s < S; ++s) {
      const int64_t count = rows[s] * int64_t(first[r + 1] - first[r]);
      sc.cells[size_t(r) * S + s] = static_cast<float>(
          double(sum[size_t(r) * S + s]) / (255.0 * std::max<int64_t>(1, count)));
    }
  }
  DeriveFromCells(&sc);
  return sc;
}

ScanContextOptions ServiceScanContextOptions(int width, double metres_per_pixel) {
  radar::CartesianGeometry geometry;
  geometry.width = width;
  geometry.metres_per_pixel = metres_per_pixel;
  ScanContextOptions options;
  options.rings = 40;
  options.sectors = 120;
  options.max_range_m = geometry.HalfExtentM() * std::sqrt(2.0);
  return options;
}

std::string ScanContextCellBytes(const ScanContext& sc) {
  std::string out(sc.cells.size(), '\0');
  for (size_t c = 0; c < sc.cells.size(); ++c) {
    const double v = std::clamp(double(sc.cells[c]), 0.0, 1.0);
    out[c] = static_cast<char>(static_cast<uint8_t>(std::lround(v * 255)));
  }
  return out;
}

absl::StatusOr<ScanContext> ScanContextFromCellBytes(int rings, int sectors,
                                                     std::string_view bytes) {
  if (rings < 1 || sectors < 1 ||
      bytes.size() != static_cast<size_t>(rings) * static_cast<size_t>(sectors)) {
    return absl::InvalidArgumentError(absl::StrCat("scan context: expected ", rings, " × ",
                                                   sectors, " cell bytes, got ", bytes.size()));
  }
  ScanContext sc;
  sc.rings = rings;
  sc.sectors = sectors;
  sc.cells.resize(bytes.size());
  for (size_t c = 0; c < bytes.size(); ++c) {
    sc.cells[c] = static_cast<float>(static_cast<uint8_t>(bytes[c]) / 255.0);
  }
  DeriveFromCells(&sc);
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
      // Eight partial sums, so the compiler can keep them in one vector register.
      float part[8] = {0, 0, 0, 0, 0, 0, 0, 0};
      int r = 0;
      for (; r + 8 <= R; r += 8) {
        for (int k = 0; k < 8; ++k) part[k] += qa[r + k] * cb[r + k];
      }
      float dot = 0;
      for (; r < R; ++r) dot += qa[r] * cb[r];
      for (int k = 0; k < 8; ++k) dot += part[k];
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

double ScanContextRerankedDistance(double distance, double scan_context_distance, double weight) {
  return distance * std::exp(weight * scan_context_distance);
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
