#include "lib/place/distances.h"

#include <cblas.h>

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"

namespace radarplace::place {

const char* MetricName(Metric metric) {
  switch (metric) {
    case Metric::kCosine: return "cosine";
    case Metric::kEuclidean: return "l2";
    case Metric::kKl: return "kl";
    case Metric::kSymmetricKl: return "symmetric_kl";
    case Metric::kExpectedCosine: return "expected_cosine";
  }
  return "unknown";
}

std::string MetricNames(const std::string& separator) {
  std::string out;
  for (Metric m : kAllMetrics) absl::StrAppend(&out, out.empty() ? "" : separator, MetricName(m));
  return out;
}

absl::StatusOr<Metric> ParseMetric(const std::string& name) {
  if (name == "euclidean") return Metric::kEuclidean;
  for (Metric m : kAllMetrics) {
    if (name == MetricName(m)) return m;
  }
  return absl::InvalidArgumentError(
      absl::StrCat("metric: expected ", MetricNames("|"), ", got '", name, "'"));
}

bool MetricIsKl(Metric metric) { return metric == Metric::kKl || metric == Metric::kSymmetricKl; }

bool MetricUsesVariance(Metric metric) {
  return MetricIsKl(metric) || metric == Metric::kExpectedCosine;
}

float CosineDistance(const float* a, const float* b, int d) {
  double ab = 0, aa = 0, bb = 0;
  for (int k = 0; k < d; ++k) {
    ab += double(a[k]) * b[k];
    aa += double(a[k]) * a[k];
    bb += double(b[k]) * b[k];
  }
  if (aa <= 0 || bb <= 0) return 1.0f;  // a zero vector is orthogonal to everything
  return static_cast<float>(1.0 - ab / std::sqrt(aa * bb));
}

float EuclideanDistance(const float* a, const float* b, int d) {
  double s = 0;
  for (int k = 0; k < d; ++k) {
    const double t = double(a[k]) - b[k];
    s += t * t;
  }
  return static_cast<float>(std::sqrt(s));
}

float KlDivergence(const float* mean_q, const float* var_q, const float* mean_p,
                   const float* var_p, int d, float variance_floor) {
  double s = 0;
  for (int k = 0; k < d; ++k) {
    const double vq = std::max(var_q[k], variance_floor);
    const double vp = std::max(var_p[k], variance_floor);
    const double dm = double(mean_q[k]) - mean_p[k];
    s += std::log(vp / vq) + (vq + dm * dm) / vp - 1.0;
  }
  return static_cast<float>(0.5 * s);
}

float SymmetricKlDivergence(const float* mean_q, const float* var_q, const float* mean_p,
                            const float* var_p, int d, float variance_floor) {
  return 0.5f * (KlDivergence(mean_q, var_q, mean_p, var_p, d, variance_floor) +
                 KlDivergence(mean_p, var_p, mean_q, var_q, d, variance_floor));
}

double MeanVariance(const float* variance, int64_t d) {
  if (d <= 0) return 0.0;
  double sum = 0;
  for (int64_t k = 0; k < d; ++k) sum += variance[k];
  return sum / static_cast<double>(d);
}

float ExpectedCosineDistance(const float* mean_q, const float* var_q, const float* mean_p,
                             const float* var_p, int d) {
  double s = 0;
  for (int k = 0; k < d; ++k) {
    const double dm = double(mean_q[k]) - mean_p[k];
    s += dm * dm + std::max(var_q[k], 0.0f) + std::max(var_p[k], 0.0f);
  }
  return static_cast<float>(0.5 * s);
}

float PairDistance(Metric metric, const float* mean_q, const float* var_q, const float* mean_p,
                   const float* var_p, int d, float variance_floor) {
  switch (metric) {
    case Metric::kCosine: return CosineDistance(mean_q, mean_p, d);
    case Metric::kEuclidean: return EuclideanDistance(mean_q, mean_p, d);
    case Metric::kKl: return KlDivergence(mean_q, var_q, mean_p, var_p, d, variance_floor);
    case Metric::kSymmetricKl:
      return SymmetricKlDivergence(mean_q, var_q, mean_p, var_p, d, variance_floor);
    case Metric::kExpectedCosine: return ExpectedCosineDistance(mean_q, var_q, mean_p, var_p, d);
  }
  return 0;
}

namespace {

absl::Status CheckInputs(Metric metric, const EmbeddingView& q, const EmbeddingView& p,
                         std::vector<float>* out) {
  if (out == nullptr) return absl::InvalidArgumentError("distance matrix: out is null");
  if (q.rows < 0 || p.rows < 0) return absl::InvalidArgumentError("distance matrix: negative rows");
  if (q.dim != p.dim || q.dim <= 0) {
    return absl::InvalidArgumentError(absl::StrCat("distance matrix: query dim ", q.dim,
                                                   " vs map dim ", p.dim, " (must match, > 0)"));
  }
  if ((q.rows > 0 && q.mean == nullptr) || (p.rows > 0 && p.mean == nullptr)) {
    return absl::InvalidArgumentError("distance matrix: mean is null");
  }
  if (MetricUsesVariance(metric) && ((q.rows > 0 && q.variance == nullptr) ||
                                     (p.rows > 0 && p.variance == nullptr))) {
    return absl::InvalidArgumentError(absl::StrCat("distance matrix: metric ",
                                                   MetricName(metric),
                                                   " needs variances for query and map"));
  }
  return absl::OkStatus();
}

// C (r×c, row stride ldc) = A (r×k) · Bᵀ (c×k), all row-major.
void GemmABt(const float* a, int r, const float* b, int c, int k, float* out, int ldc) {
  cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasTrans, r, c, k, 1.0f, a, k, b, k, 0.0f, out,
              ldc);
}

// One side of the KL(q‖p) expansion for a block of rows.
// "query" form: features [σq² + μq², μq] (2d), scalar −Σ log σq².
// "map" form:   features [1/σp², −2 μp/σp²] (2d), scalar Σ log σp² + Σ μp²/σp².
// Then 2·KL = q_scalar + p_scalar + q_feat·p_feat − d.
void KlFeatures(const EmbeddingView& v, int64_t first, int count, bool as_map, float floor,
                std::vector<float>* feat, std::vector<double>* scalar) {
  const int d = v.dim;
  feat->resize(static_cast<size_t>(count) * 2 * d);
  scalar->resize(count);
  for (int r = 0; r < count; ++r) {
    const float* mu = v.mean + (first + r) * d;
    const float* var = v.variance + (first + r) * d;
    float* f = feat->data() + static_cast<size_t>(r) * 2 * d;
    double s = 0;
    for (int k = 0; k < d; ++k) {
      const float vv = std::max(var[k], floor);
      if (as_map) {
        const float inv = 1.0f / vv;
        f[k] = inv;
        f[d + k] = -2.0f * mu[k] * inv;
        s += std::log(double(vv)) + double(mu[k]) * mu[k] * inv;
      } else {
        f[k] = vv + mu[k] * mu[k];
        f[d + k] = mu[k];
        s -= std::log(double(vv));
      }
    }
    (*scalar)[r] = s;
  }
}

// ‖μ‖² per row, plus Σ σ² when `with_variance` (the expected cosine distance's rows).
void SquaredNorms(const EmbeddingView& v, int64_t first, int count, bool with_variance,
                  std::vector<double>* out) {
  out->resize(count);
  for (int r = 0; r < count; ++r) {
    const float* x = v.mean + (first + r) * v.dim;
    double s = 0;
    for (int k = 0; k < v.dim; ++k) s += double(x[k]) * x[k];
    if (with_variance) {
      const float* var = v.variance + (first + r) * v.dim;
      for (int k = 0; k < v.dim; ++k) s += std::max(var[k], 0.0f);
    }
    (*out)[r] = s;
  }
}

}  // namespace

absl::Status DistanceMatrix(Metric metric, const EmbeddingView& queries, const EmbeddingView& map,
                            std::vector<float>* out, const DistanceMatrixOptions& options) {
  if (auto s = CheckInputs(metric, queries, map, out); !s.ok()) return s;
  const int64_t n = queries.rows, m = map.rows;
  const int d = queries.dim;
  out->assign(static_cast<size_t>(n) * m, 0.0f);
  if (n == 0 || m == 0) return absl::OkStatus();
  const int br = std::max(1, options.block_rows);
  const int bc = std::max(1, options.block_cols);
  const float floor = options.variance_floor;

  std::vector<float> tile, qfeat, pfeat, tile2, qfeat2, pfeat2;
  std::vector<double> qs, ps, qs2, ps2;
  // Map blocks outer: the map side's features are built once per map block; query
  // features are rebuilt per tile, which is O(d) per row and small next to the GEMM.
  const bool expected = metric == Metric::kExpectedCosine;
  for (int64_t j0 = 0; j0 < m; j0 += bc) {
    const int cols = static_cast<int>(std::min<int64_t>(bc, m - j0));
    if (MetricIsKl(metric)) {
      KlFeatures(map, j0, cols, /*as_map=*/true, floor, &pfeat, &ps);
      if (metric == Metric::kSymmetricKl) KlFeatures(map, j0, cols, false, floor, &pfeat2, &ps2);
    } else {
      SquaredNorms(map, j0, cols, expected, &ps);
    }
    for (int64_t i0 = 0; i0 < n; i0 += br) {
      const int rows = static_cast<int>(std::min<int64_t>(br, n - i0));
      tile.resize(static_cast<size_t>(rows) * cols);
      if (MetricIsKl(metric)) {
        KlFeatures(queries, i0, rows, /*as_map=*/false, floor, &qfeat, &qs);
        GemmABt(qfeat.data(), rows, pfeat.data(), cols, 2 * d, tile.data(), cols);
        if (metric == Metric::kSymmetricKl) {
          // KL(p‖q): the map plays the query role against the query block as "map".
          KlFeatures(queries, i0, rows, true, floor, &qfeat2, &qs2);
          tile2.resize(tile.size());
          GemmABt(qfeat2.data(), rows, pfeat2.data(), cols, 2 * d, tile2.data(), cols);
        }
        for (int r = 0; r < rows; ++r) {
          float* o = out->data() + (i0 + r) * m + j0;
          for (int c = 0; c < cols; ++c) {
            const double two_kl = qs[r] + ps[c] + tile[size_t(r) * cols + c] - d;
            double v = 0.5 * two_kl;
            if (metric == Metric::kSymmetricKl) {
              const double two_kl_rev = qs2[r] + ps2[c] + tile2[size_t(r) * cols + c] - d;
              v = 0.5 * (v + 0.5 * two_kl_rev);
            }
            o[c] = static_cast<float>(std::max(0.0, v));  // KL ≥ 0; rounding can dip below
          }
        }
      } else {
        SquaredNorms(queries, i0, rows, expected, &qs);
        GemmABt(queries.mean + i0 * d, rows, map.mean + j0 * d, cols, d, tile.data(), cols);
        for (int r = 0; r < rows; ++r) {
          float* o = out->data() + (i0 + r) * m + j0;
          for (int c = 0; c < cols; ++c) {
            const double dot = tile[size_t(r) * cols + c];
            if (metric == Metric::kCosine) {
              const double nn = qs[r] * ps[c];
              o[c] = nn > 0 ? static_cast<float>(1.0 - dot / std::sqrt(nn)) : 1.0f;
            } else if (expected) {
              o[c] = static_cast<float>(std::max(0.0, 0.5 * (qs[r] + ps[c] - 2 * dot)));
            } else {
              o[c] = static_cast<float>(std::sqrt(std::max(0.0, qs[r] + ps[c] - 2 * dot)));
            }
          }
        }
      }
    }
  }
  return absl::OkStatus();
}

absl::Status NaiveDistanceMatrix(Metric metric, const EmbeddingView& queries,
                                 const EmbeddingView& map, std::vector<float>* out,
                                 float variance_floor) {
  if (auto s = CheckInputs(metric, queries, map, out); !s.ok()) return s;
  const int d = queries.dim;
  out->assign(static_cast<size_t>(queries.rows) * map.rows, 0.0f);
  for (int64_t i = 0; i < queries.rows; ++i) {
    for (int64_t j = 0; j < map.rows; ++j) {
      (*out)[i * map.rows + j] = PairDistance(
          metric, queries.mean + i * d, queries.variance ? queries.variance + i * d : nullptr,
          map.mean + j * d, map.variance ? map.variance + j * d : nullptr, d, variance_floor);
    }
  }
  return absl::OkStatus();
}

absl::Status ShrinkFamilyVariances(float* variance, int64_t rows, int dim, int samples,
                                   double prior_samples) {
  if (samples < 2) {
    return absl::InvalidArgumentError(absl::StrCat(
        "variance shrinkage: families of ", samples,
        " samples have no sampling noise to shrink (deterministic or closed-form families)"));
  }
  if (!(prior_samples >= 0) || !std::isfinite(prior_samples)) {
    return absl::InvalidArgumentError(
        absl::StrCat("variance shrinkage: prior samples must be >= 0, got ", prior_samples));
  }
  if (prior_samples == 0 || rows <= 0 || dim <= 0) return absl::OkStatus();
  const double kept = samples - 1;
  const double total = kept + prior_samples;
  for (int64_t r = 0; r < rows; ++r) {
    float* v = variance + r * dim;
    double mean = 0;
    for (int k = 0; k < dim; ++k) mean += v[k];
    mean /= dim;
    for (int k = 0; k < dim; ++k) v[k] = static_cast<float>((kept * v[k] + prior_samples * mean) / total);
  }
  return absl::OkStatus();
}

namespace {

double MeanLogVariance(const float* v, int dim, float floor) {
  double sum = 0;
  for (int k = 0; k < dim; ++k) sum += std::log(std::max(v[k], floor));
  return sum / dim;
}

}  // namespace

double GeometricMeanVariance(const float* variance, int64_t rows, int dim, float floor) {
  if (rows <= 0 || dim <= 0) return 0;
  double sum = 0;
  for (int64_t r = 0; r < rows; ++r) sum += MeanLogVariance(variance + r * dim, dim, floor);
  return std::exp(sum / rows);
}

absl::Status NormalizeFamilyVarianceScale(float* variance, int64_t rows, int dim, float floor,
                                          double target) {
  if (!(target > 0) || !std::isfinite(target)) {
    return absl::InvalidArgumentError(
        absl::StrCat("variance scale: the target must be a finite number > 0, got ", target));
  }
  if (!(floor > 0)) {
    return absl::InvalidArgumentError(
        absl::StrCat("variance scale: the floor must be > 0, got ", floor));
  }
  if (rows <= 0 || dim <= 0) return absl::OkStatus();
  const double log_target = std::log(target);
  for (int64_t r = 0; r < rows; ++r) {
    float* v = variance + r * dim;
    const double factor = std::exp(log_target - MeanLogVariance(v, dim, floor));
    for (int k = 0; k < dim; ++k) v[k] = static_cast<float>(std::max(v[k], floor) * factor);
  }
  return absl::OkStatus();
}

}  // namespace radarplace::place
