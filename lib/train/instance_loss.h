// INTERNAL (libtorch). Ye et al.'s invariant & spreading instance loss (CVPR 2019), as
// their reference code computes it.
//
// `embeddings` is [2m, d]: rows 0..m−1 are x_1..x_m, rows m..2m−1 their positives
// x̂_1..x̂_m. Rows are L2-normalised; s_ik = f_i·f_k; for every row i (all 2m are
// anchors) with pair i⁺ = (i + m) mod 2m:
//   p_ik = exp(s_ik/τ) / Σ_{l≠i} exp(s_il/τ)
//   L    = −(1/2m) Σ_i [ log p_{i,i⁺} + Σ_{k∉{i,i⁺}} log(1 − p_ik) ]
// The "other" rows are detached (s_ik = f_i·sg(f_k)): gradient flows through the
// anchor row only. log(1 − p) is evaluated as log1p(−min(p, 1 − 1e-6)) so that a
// collapsed batch gives a large finite loss instead of −log(0).
#pragma once

#include <torch/torch.h>

namespace radarplace::train {

inline constexpr double kDefaultTemperature = 0.1;

// Scalar loss (a 0-dim tensor, differentiable w.r.t. `embeddings`). Requires an even
// number of rows ≥ 4 (m ≥ 2); throws c10::Error otherwise.
torch::Tensor InstanceLoss(const torch::Tensor& embeddings, double temperature = kDefaultTemperature);

// The same loss on given [2m, 2m] logits (s_ik/τ above; larger = more alike; the diagonal
// is ignored). Gradient flows wherever `logits` carries it.
torch::Tensor InstanceLossOfLogits(const torch::Tensor& logits);

}  // namespace radarplace::train
