#include "lib/train/instance_loss.h"

namespace radarplace::train {

torch::Tensor InstanceLoss(const torch::Tensor& embeddings, double temperature) {
  TORCH_CHECK(embeddings.dim() == 2, "InstanceLoss: expected [2m, d], got ", embeddings.sizes());
  TORCH_CHECK(temperature > 0, "InstanceLoss: temperature must be > 0, got ", temperature);
  const auto f = embeddings / embeddings.norm(2, {1}, true).clamp_min(1e-12);
  // Anchors carry the gradient; the rows they are compared with are constants.
  return InstanceLossOfLogits(torch::matmul(f, f.detach().t()) / temperature);
}

torch::Tensor InstanceLossOfLogits(const torch::Tensor& logits) {
  TORCH_CHECK(logits.dim() == 2 && logits.size(0) == logits.size(1),
              "InstanceLoss: expected [2m, 2m] logits, got ", logits.sizes());
  const int64_t n = logits.size(0);
  TORCH_CHECK(n >= 4 && n % 2 == 0, "InstanceLoss: expected an even number >= 4 of rows, got ", n);
  const int64_t m = n / 2;
  const auto device = logits.device();
  const auto eye = torch::eye(n, torch::TensorOptions().dtype(torch::kBool).device(device));
  const auto masked = logits.masked_fill(eye, -std::numeric_limits<float>::infinity());
  const auto log_p = torch::log_softmax(masked, 1);  // log p_ik over l ≠ i; −inf on the diagonal
  const auto pair = (torch::arange(n, torch::TensorOptions().dtype(torch::kLong).device(device)) + m) % n;
  const auto log_p_pos = log_p.gather(1, pair.unsqueeze(1)).squeeze(1);  // [2m]
  // Negatives: every k ∉ {i, i⁺}.
  auto negative = ~eye;
  negative.scatter_(1, pair.unsqueeze(1), false);
  const auto p = log_p.exp().clamp_max(1.0 - 1e-6);
  const auto log_not = torch::log1p(-p).masked_fill(~negative, 0.0);
  return -(log_p_pos + log_not.sum(1)).sum() / static_cast<double>(n);
}

}  // namespace radarplace::train
