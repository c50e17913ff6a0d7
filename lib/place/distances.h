// Place similarity: the distances the paper compares embeddings with.
//
// Deterministic embeddings: cosine distance 1 − a·b/(|a||b|) and Euclidean distance.
// MC-dropout families (diagonal Gaussians N(μ, σ²)): the Kullback–Leibler divergence
//   KL(q‖p) = ½ Σ_d [ log(σp²/σq²) + (σq² + (μq − μp)²)/σp² − 1 ]
// with q the QUERY family and p the MAP family. This direction divides by the map's
// variances, which are stored once per place, so the map side can be precomputed and a
// whole query×map matrix becomes one matrix product. The symmetric form
// ½ (KL(q‖p) + KL(p‖q)) is offered as Metric::kSymmetricKl.
//
// The expected cosine distance (Metric::kExpectedCosine) scores the same families the
// other way round: ½ E‖x_q − x_p‖² over independent samples x_q, x_p of the two families,
//   ½ ( ‖μq − μp‖² + Σ_d σq² + Σ_d σp² ),
// which is 1 − E[cos(x_q, x_p)] when every sample has unit length (sampled families of an
// L2-normalised embedding: then Σ σ² = 1 − ‖μ‖²). A wide family counts as farther from
// everything, where KL(q‖p), dividing by the place's variances, draws every query closer to
// a wide place. It needs no variance floor.
//
// In the KL metrics every variance is clamped below at `variance_floor`: a dimension that
// dropout never touches has σ² = 0 and would make the divergence infinite.
//
// All functions are pure and thread-safe.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace radarplace::place {

enum class Metric {
  kCosine,        // 1 − cos(a, b) on deterministic embeddings (or means), in [0, 2]
  kEuclidean,     // ‖a − b‖₂ on deterministic embeddings (or means)
  kKl,            // KL(query ‖ map) between diagonal Gaussians
  kSymmetricKl,   // ½ (KL(q‖p) + KL(p‖q))
  kExpectedCosine,  // ½ E‖x_q − x_p‖² over independent family samples
};

inline constexpr Metric kAllMetrics[] = {Metric::kCosine, Metric::kEuclidean, Metric::kKl,
                                         Metric::kSymmetricKl, Metric::kExpectedCosine};

// "cosine", "l2", "kl", "symmetric_kl", "expected_cosine".
const char* MetricName(Metric metric);
// Every metric's name in kAllMetrics order, joined by `separator` (for help and errors,
// so that a new metric is listed wherever the names are).
std::string MetricNames(const std::string& separator);
// Accepts the names above (and "euclidean" for kEuclidean). Error names the bad value.
absl::StatusOr<Metric> ParseMetric(const std::string& name);
// Whether the metric needs variances (families) rather than single vectors.
bool MetricUsesVariance(Metric metric);
// Whether it is one of the KL divergences (the metrics that divide by variances, so
// floor them).
bool MetricIsKl(Metric metric);

inline constexpr float kDefaultVarianceFloor = 1e-6f;

// A row-major rows×dim matrix that the caller owns. `variance` is null for
// deterministic embeddings; when present it is rows×dim like `mean`.
struct EmbeddingView {
  const float* mean = nullptr;
  const float* variance = nullptr;
  int64_t rows = 0;
  int dim = 0;
};

// Single-pair distances. `d` is the dimension.
float CosineDistance(const float* a, const float* b, int d);
float EuclideanDistance(const float* a, const float* b, int d);
// KL(q‖p) with both variances clamped at `variance_floor`.
float KlDivergence(const float* mean_q, const float* var_q, const float* mean_p,
                   const float* var_p, int d, float variance_floor = kDefaultVarianceFloor);
float SymmetricKlDivergence(const float* mean_q, const float* var_q, const float* mean_p,
                            const float* var_p, int d,
                            float variance_floor = kDefaultVarianceFloor);
// The mean of a family's `d` variances: its width as one number (the map service's
// query_uncertainty). 0 for d ≤ 0.
double MeanVariance(const float* variance, int64_t d);
// ½ (‖μq − μp‖² + Σ σq² + Σ σp²); negative variances (rounding) count as 0.
float ExpectedCosineDistance(const float* mean_q, const float* var_q, const float* mean_p,
                             const float* var_p, int d);
// Dispatches on `metric`; variances are ignored by kCosine/kEuclidean.
float PairDistance(Metric metric, const float* mean_q, const float* var_q, const float* mean_p,
                   const float* var_p, int d, float variance_floor = kDefaultVarianceFloor);

struct DistanceMatrixOptions {
  // Tile size: at most block_rows queries × block_cols map rows are expanded into
  // scratch at once (besides the output), so memory stays O(block·dim).
  int block_rows = 256;
  int block_cols = 1024;
  float variance_floor = kDefaultVarianceFloor;
};

// out[i·map.rows + j] = distance(query i, map j), computed tile by tile with BLAS sgemm:
//   cosine/L2 from dot products and norms (the expected cosine distance adds each row's
//   variance sum to its squared norm); KL from the expansion
//   Σ (μq−μp)²/σp² = Σ μq²/σp² − 2 μq·(μp/σp²) + Σ μp²/σp²  and  Σ σq²/σp² = σq²·(1/σp²),
// i.e. one product of [σq²+μq², μq] with [1/σp²; −2μp/σp²] per tile.
// Errors: mismatched dims, missing variances for a metric that scores families.
absl::Status DistanceMatrix(Metric metric, const EmbeddingView& queries,
                            const EmbeddingView& map, std::vector<float>* out,
                            const DistanceMatrixOptions& options = {});

// Shrinks each row's variances toward that row's mean variance, as if `prior_samples`
// pseudo-samples at the row's mean variance joined the `samples` the family was drawn
// from: σ̂² = ((T−1)·s² + ν·s̄²) / (T−1+ν). A dimension that was exactly 0 in all T
// passes (a ReLU off throughout) gets a small positive variance on the family's own
// scale instead of the fixed floor. ν = 0 leaves the variances as they are.
// Errors: samples < 2, ν < 0 or not finite.
absl::Status ShrinkFamilyVariances(float* variance, int64_t rows, int dim, int samples,
                                   double prior_samples);

// Removes each family's overall variance scale, keeping its shape across dimensions:
// every row's variances (clamped at `floor` first) are multiplied so that their geometric
// mean becomes `target`. KL(q‖p) divides by the map family's variances, so a place whose
// family is wide overall draws every query closer, right match or wrong; after this only
// how the spread differs between dimensions weighs the mean difference.
// Errors: target not finite or not > 0, floor not > 0.
absl::Status NormalizeFamilyVarianceScale(float* variance, int64_t rows, int dim, float floor,
                                          double target);
// The geometric mean over rows of each row's geometric-mean variance (clamped at
// `floor`): the common scale NormalizeFamilyVarianceScale can bring a route's families to.
// 0 for no rows.
double GeometricMeanVariance(const float* variance, int64_t rows, int dim, float floor);

// The reference: every pair through PairDistance, no BLAS. For tests and benchmarks.
absl::Status NaiveDistanceMatrix(Metric metric, const EmbeddingView& queries,
                                 const EmbeddingView& map, std::vector<float>* out,
                                 float variance_floor = kDefaultVarianceFloor);

}  // namespace radarplace::place
