#include "lib/train/family_loss.h"

#include "lib/train/instance_loss.h"

namespace radarplace::train {

torch::Tensor FamilyKlMatrix(const torch::Tensor& mean, const torch::Tensor& variance,
                             double variance_floor) {
  TORCH_CHECK(mean.dim() == 2 && mean.sizes() == variance.sizes(),
              "FamilyKlMatrix: expected means and variances of one [n, d] shape, got ",
              mean.sizes(), " and ", variance.sizes());
  const auto v = variance.clamp_min(variance_floor);
  const auto inv = 1.0 / v;                      // [n, d]
  const auto log_v = v.log();
  const int64_t d = mean.size(1);
  // ½ Σ_j [log v_kj − log v_ij + v_ij / v_kj + (μ_ij − μ_kj)² / v_kj − 1], expanded so
  // that every term is a product of an [n, d] row of i with one of k.
  const auto log_det_k = log_v.sum(1).unsqueeze(0);                    // [1, n]
  const auto log_det_i = log_v.sum(1).unsqueeze(1);                    // [n, 1]
  const auto trace = torch::matmul(v, inv.t());                        // Σ v_i / v_k
  const auto quad_i = torch::matmul(mean * mean, inv.t());             // Σ μ_i² / v_k
  const auto cross = torch::matmul(mean, (mean * inv).t());            // Σ μ_i μ_k / v_k
  const auto quad_k = (mean * mean * inv).sum(1).unsqueeze(0);         // Σ μ_k² / v_k
  return 0.5 * (log_det_k - log_det_i + trace + quad_i - 2 * cross + quad_k -
                static_cast<double>(d));
}

torch::Tensor FamilyInstanceLoss(const torch::Tensor& mean, const torch::Tensor& variance,
                                 double temperature, FamilyLossTrains trains) {
  TORCH_CHECK(temperature > 0, "FamilyInstanceLoss: temperature must be > 0, got ", temperature);
  const auto kl = FamilyKlMatrix(
      trains == FamilyLossTrains::kVariancesOnly ? mean.detach() : mean, variance);
  const int64_t n = kl.size(0);  // InstanceLossOfLogits checks it is even and >= 4
  const auto off = ~torch::eye(n, torch::TensorOptions().dtype(torch::kBool).device(kl.device()));
  const auto scale = kl.detach().masked_select(off).median().clamp_min(1e-12);
  return InstanceLossOfLogits(-kl / (scale * temperature));
}

}  // namespace radarplace::train
