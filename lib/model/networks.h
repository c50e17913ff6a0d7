// INTERNAL (includes libtorch; only lib/model, lib/train and their tests/benches may
// include it). The embedding network: a convolutional trunk and a dropout head.
//
//   vgg19:     torchvision's VGG-19 `features` (first conv takes 1 channel) and
//              `avgpool` (7×7), flattened to 25088.
//   resnet152: torchvision's ResNet-152 up to `avgpool` (conv1 takes 1 channel), 2048.
//   lite:      five conv3×3(+ReLU)+maxpool2 stages 16-32-64-128-128, adaptive 4×4 pool, 2048.
//   ring:      the W×W image resampled (bilinear) to a polar grid of W azimuths × W/2
//              rings of one pixel, then the lite stages with convolutions circular in
//              azimuth (zero-padded in range) and pools 2×2, 2×2, 2×2, 2×1, 2×1
//              (azimuth × range); finally max and mean over azimuth per channel and
//              ring: 2·128·W/16 features. A heading change is a circular shift of the
//              polar grid, which the azimuth pooling removes, so reversed roads need no
//              training to match (Kidnapped Radar's cylindrical convolutions, in spirit).
//   head:      `classifier` = fc6 → ReLU → Dropout → fc7 → ReLU → Dropout (the shape of
//              torchvision's VGG classifier without its last layer), or with head
//              "projection" fc6 → ReLU → Dropout → fc7; both fc layers d wide, then L2
//              normalisation. Parameters keep the indices 0 (fc6) and 3 (fc7) either way.
// Parameter and buffer names are torchvision's ("features.0.weight", "layer1.0.bn1.
// running_mean", "classifier.0.weight") so that state dicts travel to Python unchanged.
//
// Dropout is applied functionally with an explicit `stochastic` flag (never through the
// module's train/eval state), so MC-dropout inference from many threads is safe.
// Thread-safety: const use (Trunk/Head under NoGradGuard, module in eval mode) is safe
// from many threads; training is single-threaded.
#pragma once

#include <functional>
#include <optional>
#include <vector>

#include <torch/torch.h>

#include "lib/model/network_config.h"

namespace radarplace::model {

class EmbeddingNetImpl : public torch::nn::Module {
 public:
  explicit EmbeddingNetImpl(const NetworkConfig& config);

  const NetworkConfig& config() const { return config_; }
  // Length of the trunk's flattened output (input of fc6).
  int64_t feature_dim() const { return feature_dim_; }

  // [n, 1, W, W] → [n, feature_dim]. BatchNorm (resnet152) follows the module's mode.
  torch::Tensor Trunk(const torch::Tensor& images);
  // fc6 → ReLU: the deterministic part of the head (dropout comes after it).
  torch::Tensor HeadPre(const torch::Tensor& features);
  // Dropout → fc7 (→ ReLU → Dropout for "classifier") → L2 normalise. Dropout is active
  // iff `stochastic`; masks come from `generator` when given (reproducible), else the
  // global RNG.
  torch::Tensor HeadPost(const torch::Tensor& hidden, bool stochastic,
                         std::optional<at::Generator> generator = std::nullopt);
  // Stochastic HeadPost whose rows fall into group_seeds.size() equal consecutive groups,
  // group g's masks drawn from group_seeds[g] alone: a group's output depends only on
  // its rows and its seed, not on the other groups in the batch (CPU only).
  torch::Tensor HeadPostSeeded(const torch::Tensor& hidden,
                               const std::vector<uint64_t>& group_seeds);
  // The per-dimension variances of HeadPost(hidden, true) in closed form, [n, d]: the
  // family's spread as infinitely many dropout samples would estimate it, with no
  // sampling noise. Projection head only (its one dropout sits before fc7); throws
  // c10::Error for the classifier head. With m the dropout mask, z = W (h ⊙ m) + b has
  // mean z0 = W h + b and covariance Σ = c · W diag(h²) Wᵀ, c = p / (1 − p); the
  // L2-normalised output y = z / |z| is linearised about y0 = z0 / |z0|, whose Jacobian
  // is J = (I − y0 y0ᵀ) / |z0|, so Var(y_j) ≈ (J Σ Jᵀ)_jj. The family's centre is y0,
  // HeadPost(hidden, false).
  torch::Tensor ClosedFormVariance(const torch::Tensor& hidden);
  // The whole head: HeadPost(HeadPre(features)).
  torch::Tensor Head(const torch::Tensor& features, bool stochastic,
                     std::optional<at::Generator> generator = std::nullopt);
  // Trunk then head.
  torch::Tensor forward(const torch::Tensor& images, bool stochastic);

 private:
  NetworkConfig config_;
  int64_t feature_dim_ = 0;
  torch::Tensor RingTrunk(const torch::Tensor& images);
  torch::Tensor HeadTail(torch::Tensor x, const std::function<torch::Tensor(torch::Tensor, int)>& drop);

  // vgg19 / lite / ring
  torch::nn::Sequential features_{nullptr};
  // ring: grid_sample coordinates [1, A, R, 2] of the polar cells (not a parameter)
  torch::Tensor polar_grid_;
  torch::nn::AdaptiveAvgPool2d avgpool_{nullptr};
  // resnet152
  torch::nn::Conv2d conv1_{nullptr};
  torch::nn::BatchNorm2d bn1_{nullptr};
  torch::nn::Sequential layers_[4] = {nullptr, nullptr, nullptr, nullptr};
  // head: indices 0 (fc6) and 3 (fc7) hold parameters, as in torchvision.
  torch::nn::Sequential classifier_{nullptr};
  torch::nn::Linear fc6_{nullptr};
  torch::nn::Linear fc7_{nullptr};
};
TORCH_MODULE(EmbeddingNet);

// Inverted dropout: x·mask, mask = Bernoulli(1−p)/(1−p). Identity when !active or p == 0.
// Differentiable (the mask is a constant). On CPU the mask comes from DropoutMask with one
// seed drawn from `generator` (reproducible) or libtorch's global generator (follows
// torch::manual_seed): ~10x cheaper than libtorch's serial bernoulli_, which made up half
// the extra cost of an MC-dropout family.
torch::Tensor FunctionalDropout(const torch::Tensor& x, double p, bool active,
                                std::optional<at::Generator> generator);

// One 64-bit draw from a CPU generator (libtorch's global one when none is given).
uint64_t DrawSeed(std::optional<at::Generator> generator);

// A float dropout mask of the given shape: each entry 1/(1−p) with probability 1−p, else
// 0, from a counter-based hash of (seed, index), so the mask depends only on the seed.
torch::Tensor DropoutMask(at::IntArrayRef sizes, double p, uint64_t seed);

// DropoutMask for a tensor whose rows fall into seeds.size() equal consecutive groups,
// group g's block being DropoutMask(block shape, p, seeds[g]).
torch::Tensor GroupedDropoutMask(at::IntArrayRef sizes, double p,
                                 const std::vector<uint64_t>& seeds);

// A seed for dropout layer `layer` derived from a base seed (SplitMix64 of both).
uint64_t LayerSeed(uint64_t base, int layer);

// Total number of elements in the trunk's parameters (the head excluded).
int64_t TrunkParameterCount(EmbeddingNetImpl& net);

}  // namespace radarplace::model
