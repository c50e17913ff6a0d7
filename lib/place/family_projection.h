// A learned linear map from a model's d-dimensional MC-dropout families to k ≪ d
// dimensions, for routes that store compact families (fleet-scale maps).
//
// Fit once per model by PCA on embeddings of training forays: the k leading
// eigenvectors of the means' covariance, rows orthonormal. A family (μ, σ²) maps to
//   ỹ = P (μ − c)                 the projected mean,
//   ṽᵢ = Σⱼ Pᵢⱼ² σⱼ²               the diagonal of P diag(σ²) Pᵀ (the projected variance),
// and, when whitened, the cosine search runs on yᵢ = ỹᵢ / sᵢ with sᵢ = √(λᵢ + ε).
// Whitening changes only the cosine ranking: a diagonal-Gaussian KL divergence is
// invariant to rescaling a dimension, so KL re-ranking uses ỹ and ṽ either way.
// Because each row of P has unit norm, ṽᵢ is a weighted mean of the σⱼ², so the
// projected variance keeps the family's bound (≤ 2, see family_bounds.h).
//
// A projection belongs to one model: Project refuses families of another model id,
// since the same dimensions of another model's embedding mean something else.
// Torch-free; immutable after Fit/Deserialize, so thread-safe.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace radarplace::place {

struct ProjectionFitOptions {
  int out_dim = 64;     // k: 1 ≤ k ≤ min(d, number of training means)
  bool whiten = false;  // cosine on whitened components (see above)
};

class FamilyProjection {
 public:
  // PCA of `n` means of `in_dim` floats (row-major), for the model `model_id`.
  // INVALID_ARGUMENT when k is out of range or fewer than k means are given.
  static absl::StatusOr<FamilyProjection> Fit(const std::string& model_id, int in_dim,
                                              const float* means, int64_t n,
                                              const ProjectionFitOptions& options);

  const std::string& model_id() const { return model_id_; }
  int in_dim() const { return in_dim_; }
  int out_dim() const { return out_dim_; }
  bool whiten() const { return whiten_; }
  // λ of the kept components, descending, and the fraction of the means' variance
  // they hold (what the projection keeps of the map's spread).
  const std::vector<float>& eigenvalues() const { return eigenvalues_; }
  double explained_variance() const { return explained_variance_; }
  // sᵢ (all 1 when not whitened): the search space is ỹ / s.
  const std::vector<float>& search_scale() const { return scale_; }

  // ỹ and ṽ (out_dim floats each) of a family of in_dim floats. `variance` and
  // `projected_variance` may both be null. FAILED_PRECONDITION when `model_id` is not
  // the projection's.
  absl::Status Project(const std::string& model_id, const float* mean, const float* variance,
                       float* projected_mean, float* projected_variance) const;

  // A self-contained image (magic, version, model id, sizes, matrices, FNV-1a
  // checksum); Deserialize rejects truncated, corrupted or foreign data, naming what.
  std::string Serialize() const;
  static absl::StatusOr<FamilyProjection> Deserialize(std::string_view bytes);
  // The file a model folder keeps its projection in, and reading/writing it
  // atomically (errors name the path).
  static constexpr char kFileName[] = "projection.bin";
  absl::Status Save(const std::string& path) const;
  static absl::StatusOr<FamilyProjection> Load(const std::string& path);

 private:
  // Finite centre of norm ≤ 1, unit-length component rows, search scales in
  // [1e-6, 1e3]; the message says which fails.
  absl::Status CheckShape() const;

  std::string model_id_;
  int in_dim_ = 0;
  int out_dim_ = 0;
  bool whiten_ = false;
  double explained_variance_ = 0;
  std::vector<float> center_;       // c, in_dim
  std::vector<float> components_;   // P, out_dim × in_dim, row-major
  std::vector<float> eigenvalues_;  // out_dim
  std::vector<float> scale_;        // out_dim
};

}  // namespace radarplace::place
