// INTERNAL (libtorch). A loss on MC-dropout families, not only on their centres (an
// addition to the paper): the instance loss (instance_loss.h) whose similarity is the
// negative KL divergence between the batch's families, so that training shapes the
// variances that KL ranking divides by. The families are the closed-form ones of the
// projection head (EmbeddingNetImpl::ClosedFormVariance), differentiable in the
// network's weights.
//
// For rows i, k of the batch (rows 0..m−1 and their positives m..2m−1, as in
// InstanceLoss), K_ik = KL(N(μ_i, σ_i²) ‖ N(μ_k, σ_k²)) with variances clamped at 1e-6
// (the services' floor), the query i against the map place k, as the map service ranks.
// The logits are −K_ik / (τ · κ), κ the median of the batch's off-diagonal K (a constant):
// KL's units scale with d and the variances, and one scale for the whole batch keeps
// what a shared threshold sees, which places draw every query close. Neither side is
// detached, so a place whose wide family draws other queries is pushed to narrow it.
#pragma once

#include <torch/torch.h>

namespace radarplace::train {

// [n, n] matrix of KL(i ‖ k) for n diagonal Gaussians, means and variances [n, d].
torch::Tensor FamilyKlMatrix(const torch::Tensor& mean, const torch::Tensor& variance,
                             double variance_floor = 1e-6);

// Which parts of the families the loss trains: both (the default above), or the variances
// only, the means detached in it so that its gradient reaches a network only through the
// variances and the embeddings are left to the instance loss on them.
enum class FamilyLossTrains { kMeansAndVariances, kVariancesOnly };

// The loss above (0-dim, differentiable w.r.t. variance, and w.r.t. mean unless
// kVariancesOnly). Requires an even number of rows ≥ 4; throws c10::Error otherwise or
// when the shapes differ.
torch::Tensor FamilyInstanceLoss(const torch::Tensor& mean, const torch::Tensor& variance,
                                 double temperature,
                                 FamilyLossTrains trains = FamilyLossTrains::kMeansAndVariances);

}  // namespace radarplace::train
