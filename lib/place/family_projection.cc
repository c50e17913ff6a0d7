#include "lib/place/family_projection.h"

#include <faiss/VectorTransform.h>

#include <cmath>
#include <cstring>
#include <numeric>

#include "absl/strings/str_cat.h"
#include "lib/common/env.h"
#include "lib/place/byte_image.h"

namespace radarplace::place {

namespace {

constexpr char kMagic[8] = {'R', 'P', 'P', 'R', 'O', 'J', '0', '1'};
constexpr uint32_t kVersion = 1;
// Whitening divides by √(λᵢ + ε); ε relative to the leading eigenvalue keeps the
// weakest kept components from being blown up to noise.
constexpr double kWhitenEpsilon = 1e-3;

}  // namespace

absl::StatusOr<FamilyProjection> FamilyProjection::Fit(const std::string& model_id, int in_dim,
                                                       const float* means, int64_t n,
                                                       const ProjectionFitOptions& options) {
  const int k = options.out_dim;
  if (in_dim < 1 || k < 1 || k > in_dim) {
    return absl::InvalidArgumentError(
        absl::StrCat("projection: out_dim must be in [1, ", in_dim, "], got ", k));
  }
  if (n < k) {
    return absl::InvalidArgumentError(absl::StrCat("projection: fitting ", k,
                                                   " components needs at least ", k,
                                                   " means, got ", n));
  }
  faiss::PCAMatrix pca(in_dim, k, /*eigen_power=*/0, /*random_rotation=*/false);
  pca.max_points_per_d = static_cast<size_t>(n);  // use every mean given
  pca.train(n, means);
  FamilyProjection p;
  p.model_id_ = model_id;
  p.in_dim_ = in_dim;
  p.out_dim_ = k;
  p.whiten_ = options.whiten;
  p.center_ = pca.mean;
  p.components_.assign(pca.A.begin(), pca.A.begin() + static_cast<size_t>(k) * in_dim);
  p.eigenvalues_.assign(pca.eigenvalues.begin(), pca.eigenvalues.begin() + k);
  const double total = std::accumulate(pca.eigenvalues.begin(), pca.eigenvalues.end(), 0.0);
  const double kept = std::accumulate(p.eigenvalues_.begin(), p.eigenvalues_.end(), 0.0);
  p.explained_variance_ = total > 0 ? kept / total : 0;
  if (auto s = p.CheckShape(); !s.ok()) {
    return absl::InvalidArgumentError(absl::StrCat(
        s.message(), ": the means span fewer than ", k, " directions; fit fewer components"));
  }
  p.scale_.assign(k, 1.0f);
  if (options.whiten) {
    const double eps = kWhitenEpsilon * std::max(0.0f, p.eigenvalues_[0]) + 1e-12;
    for (int i = 0; i < k; ++i) {
      p.scale_[i] = static_cast<float>(std::sqrt(std::max(0.0f, p.eigenvalues_[i]) + eps));
    }
  }
  return p;
}

absl::Status FamilyProjection::CheckShape() const {
  // What keeps every projected family finite and within the bounds its KL needs.
  double centre = 0;
  for (float v : center_) {
    if (!std::isfinite(v)) return absl::InternalError("projection: non-finite centre");
    centre += double(v) * v;
  }
  if (std::sqrt(centre) > 1.01) {
    return absl::InternalError(absl::StrCat("projection: centre of norm ", std::sqrt(centre),
                                            " (means have norm <= 1)"));
  }
  for (int i = 0; i < out_dim_; ++i) {
    double nn = 0;
    for (int j = 0; j < in_dim_; ++j) {
      const float v = components_[size_t(i) * in_dim_ + j];
      if (!std::isfinite(v)) return absl::InternalError("projection: non-finite component");
      nn += double(v) * v;
    }
    if (std::fabs(nn - 1) > 1e-3) {
      return absl::InternalError(absl::StrCat("projection: component ", i,
                                              " has squared norm ", nn, ", not 1"));
    }
  }
  for (size_t i = 0; i < scale_.size(); ++i) {
    if (!(scale_[i] >= 1e-6f && scale_[i] <= 1e3f)) {
      return absl::InternalError(absl::StrCat("projection: scale[", i, "] = ", scale_[i],
                                              " outside [1e-6, 1e3]"));
    }
  }
  return absl::OkStatus();
}

absl::Status FamilyProjection::Project(const std::string& model_id, const float* mean,
                                       const float* variance, float* projected_mean,
                                       float* projected_variance) const {
  if (model_id != model_id_) {
    return absl::FailedPreconditionError(absl::StrCat("projection: fit for model \"", model_id_,
                                                      "\", not for model \"", model_id, "\""));
  }
  std::vector<float> centred(in_dim_);
  for (int j = 0; j < in_dim_; ++j) centred[j] = mean[j] - center_[j];
  for (int i = 0; i < out_dim_; ++i) {
    const float* row = components_.data() + static_cast<size_t>(i) * in_dim_;
    double m = 0, v = 0;
    for (int j = 0; j < in_dim_; ++j) {
      m += double(row[j]) * centred[j];
      if (variance != nullptr) v += double(row[j]) * row[j] * variance[j];
    }
    projected_mean[i] = static_cast<float>(m);
    if (variance != nullptr && projected_variance != nullptr) {
      projected_variance[i] = static_cast<float>(v);
    }
  }
  return absl::OkStatus();
}

std::string FamilyProjection::Serialize() const {
  ByteWriter w;
  w.Bytes(kMagic, sizeof(kMagic));
  w.Put(kVersion);
  w.String(model_id_);
  w.Put(static_cast<uint32_t>(in_dim_));
  w.Put(static_cast<uint32_t>(out_dim_));
  w.Put(static_cast<uint8_t>(whiten_ ? 1 : 0));
  w.Put(explained_variance_);
  w.Floats(center_);
  w.Floats(components_);
  w.Floats(eigenvalues_);
  w.Floats(scale_);
  return w.Finish();
}

absl::StatusOr<FamilyProjection> FamilyProjection::Deserialize(std::string_view bytes) {
  auto body = ByteReader::Open(bytes, kMagic, "projection");
  if (!body.ok()) return body.status();
  ByteReader& r = *body;
  uint32_t version = 0, in_dim = 0, out_dim = 0;
  uint8_t whiten = 0;
  FamilyProjection p;
  if (auto s = r.Get(&version, "version"); !s.ok()) return s;
  if (version != kVersion) {
    return absl::DataLossError(absl::StrCat("projection: version expected ", kVersion, ", got ",
                                            version));
  }
  if (auto s = r.String(&p.model_id_, "model id"); !s.ok()) return s;
  if (auto s = r.Get(&in_dim, "in_dim"); !s.ok()) return s;
  if (auto s = r.Get(&out_dim, "out_dim"); !s.ok()) return s;
  if (in_dim == 0 || in_dim > (1u << 20) || out_dim == 0 || out_dim > in_dim) {
    return absl::DataLossError(absl::StrCat("projection: implausible sizes ", in_dim, " → ",
                                            out_dim));
  }
  if (auto s = r.Get(&whiten, "whiten"); !s.ok()) return s;
  if (auto s = r.Get(&p.explained_variance_, "explained variance"); !s.ok()) return s;
  p.in_dim_ = static_cast<int>(in_dim);
  p.out_dim_ = static_cast<int>(out_dim);
  p.whiten_ = whiten != 0;
  if (auto s = r.Floats(&p.center_, in_dim, "center"); !s.ok()) return s;
  if (auto s = r.Floats(&p.components_, size_t{in_dim} * out_dim, "components"); !s.ok()) return s;
  if (auto s = r.Floats(&p.eigenvalues_, out_dim, "eigenvalues"); !s.ok()) return s;
  if (auto s = r.Floats(&p.scale_, out_dim, "scale"); !s.ok()) return s;
  if (auto s = r.ExpectEnd(); !s.ok()) return s;
  if (auto s = p.CheckShape(); !s.ok()) return absl::DataLossError(s.message());
  return p;
}

absl::Status FamilyProjection::Save(const std::string& path) const {
  return Env::Default()->WriteFileAtomically(path, Serialize());
}

absl::StatusOr<FamilyProjection> FamilyProjection::Load(const std::string& path) {
  std::string bytes;
  if (absl::Status s = Env::Default()->ReadFile(path, &bytes); !s.ok()) return s;
  auto p = Deserialize(bytes);
  if (!p.ok()) return absl::Status(p.status().code(), absl::StrCat(path, ": ", p.status().message()));
  return p;
}

}  // namespace radarplace::place
