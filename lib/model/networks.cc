#include "lib/model/networks.h"

#include <ATen/CPUGeneratorImpl.h>
#include <ATen/Parallel.h>

#include <cmath>
#include <mutex>
#include <stdexcept>
#include <string>

namespace radarplace::model {
namespace {

namespace nn = torch::nn;

// torchvision's VGG-19 configuration "E": channel counts, 0 = 2×2 max-pool.
constexpr int kVgg19Layers[] = {64,  64,  0,   128, 128, 0,   256, 256, 256, 256, 0,
                                512, 512, 512, 512, 0,   512, 512, 512, 512, 0};
constexpr int kLiteLayers[] = {16, 0, 32, 0, 64, 0, 128, 0, 128, 0};

template <size_t N>
nn::Sequential MakeVggFeatures(const int (&layers)[N], int* out_channels) {
  nn::Sequential seq;
  int in = 1;
  for (int c : layers) {
    if (c == 0) {
      seq->push_back(nn::MaxPool2d(nn::MaxPool2dOptions(2).stride(2)));
    } else {
      auto conv = nn::Conv2d(nn::Conv2dOptions(in, c, 3).padding(1));
      // torchvision's VGG init: He (fan-out) for convolutions, zero bias.
      nn::init::kaiming_normal_(conv->weight, 0.0, torch::kFanOut, torch::kReLU);
      nn::init::zeros_(conv->bias);
      seq->push_back(conv);
      seq->push_back(nn::ReLU(nn::ReLUOptions(true)));
      in = c;
    }
  }
  *out_channels = in;
  return seq;
}

// The ring trunk's stages: the lite widths, each conv3×3 + ReLU + max-pool. Convolutions
// pad range with zeros here and azimuth circularly in RingTrunk; pools halve azimuth
// five times but range only three (range cells stay metres apart).
nn::Sequential MakeRingFeatures(int* out_channels) {
  constexpr int kChannels[] = {16, 32, 64, 128, 128};
  constexpr int kRangePool[] = {2, 2, 2, 1, 1};
  nn::Sequential seq;
  int in = 1;
  for (int s = 0; s < 5; ++s) {
    auto conv = nn::Conv2d(nn::Conv2dOptions(in, kChannels[s], 3).padding({0, 1}));
    nn::init::kaiming_normal_(conv->weight, 0.0, torch::kFanOut, torch::kReLU);
    nn::init::zeros_(conv->bias);
    seq->push_back(conv);
    seq->push_back(nn::ReLU(nn::ReLUOptions(true)));
    seq->push_back(nn::MaxPool2d(nn::MaxPool2dOptions({2, kRangePool[s]}).stride({2, kRangePool[s]})));
    in = kChannels[s];
  }
  *out_channels = in;
  return seq;
}

// grid_sample coordinates of the polar cells: azimuth a (θ = 2πa/A, clockwise from
// "ahead" = image row 0) and ring r (centre (r + ½)/R of the half-width), [1, A, R, 2].
torch::Tensor PolarGrid(int azimuths, int rings) {
  auto grid = torch::empty({1, azimuths, rings, 2}, torch::kFloat32);
  auto g = grid.accessor<float, 4>();
  for (int a = 0; a < azimuths; ++a) {
    const double theta = 2.0 * M_PI * a / azimuths;
    for (int r = 0; r < rings; ++r) {
      const double rho = (r + 0.5) / rings;
      g[0][a][r][0] = static_cast<float>(rho * std::sin(theta));   // x: column
      g[0][a][r][1] = static_cast<float>(-rho * std::cos(theta));  // y: row (−1 = ahead)
    }
  }
  return grid;
}

nn::Conv2d ResNetConv(int in, int out, int kernel, int stride) {
  auto conv = nn::Conv2d(
      nn::Conv2dOptions(in, out, kernel).stride(stride).padding(kernel / 2).bias(false));
  nn::init::kaiming_normal_(conv->weight, 0.0, torch::kFanOut, torch::kReLU);
  return conv;
}

// torchvision's Bottleneck (ResNet v1.5: the stride sits on the 3×3 convolution).
class BottleneckImpl : public nn::Module {
 public:
  BottleneckImpl(int in, int planes, int stride) {
    conv1_ = register_module("conv1", ResNetConv(in, planes, 1, 1));
    bn1_ = register_module("bn1", nn::BatchNorm2d(planes));
    conv2_ = register_module("conv2", ResNetConv(planes, planes, 3, stride));
    bn2_ = register_module("bn2", nn::BatchNorm2d(planes));
    conv3_ = register_module("conv3", ResNetConv(planes, planes * 4, 1, 1));
    bn3_ = register_module("bn3", nn::BatchNorm2d(planes * 4));
    if (stride != 1 || in != planes * 4) {
      downsample_ = register_module(
          "downsample", nn::Sequential(ResNetConv(in, planes * 4, 1, stride),
                                       nn::BatchNorm2d(planes * 4)));
    }
  }
  torch::Tensor forward(const torch::Tensor& x) {
    auto y = torch::relu(bn1_(conv1_(x)));
    y = torch::relu(bn2_(conv2_(y)));
    y = bn3_(conv3_(y));
    return torch::relu(y + (downsample_ ? downsample_->forward(x) : x));
  }

 private:
  nn::Conv2d conv1_{nullptr}, conv2_{nullptr}, conv3_{nullptr};
  nn::BatchNorm2d bn1_{nullptr}, bn2_{nullptr}, bn3_{nullptr};
  nn::Sequential downsample_{nullptr};
};
TORCH_MODULE(Bottleneck);

}  // namespace

torch::Tensor FunctionalDropout(const torch::Tensor& x, double p, bool active,
                                std::optional<at::Generator> generator) {
  if (!active || p <= 0) return x;
  if (p >= 1) return x * 0;
  if (!x.is_cpu()) {
    if (!generator.has_value()) return torch::dropout(x, p, /*train=*/true);
    auto mask = torch::empty_like(x).bernoulli_(1.0 - p, *generator);
    return x * mask * (1.0 / (1.0 - p));
  }
  return x * DropoutMask(x.sizes(), p, DrawSeed(generator));
}

uint64_t DrawSeed(std::optional<at::Generator> generator) {
  at::Generator g = generator.has_value() ? *generator : at::detail::getDefaultCPUGenerator();
  std::lock_guard<std::mutex> lock(g.mutex());
  return at::check_generator<at::CPUGeneratorImpl>(g)->random64();
}

torch::Tensor DropoutMask(at::IntArrayRef sizes, double p, uint64_t seed) {
  auto mask = torch::empty(sizes, torch::kFloat32);
  float* out = mask.data_ptr<float>();
  const float kept = static_cast<float>(1.0 / (1.0 - p));
  // Keep iff the draw's top 32 bits are ≥ p·2³², so P(keep) = 1 − p to within 2⁻³².
  const uint64_t threshold = static_cast<uint64_t>(std::llround(p * 4294967296.0));
  at::parallel_for(0, mask.numel(), 1 << 14, [&](int64_t begin, int64_t end) {
    for (int64_t i = begin; i < end; ++i) {
      // SplitMix64 evaluated at counter i: the same mask for any thread count or split.
      uint64_t z = seed + static_cast<uint64_t>(i + 1) * 0x9E3779B97F4A7C15ull;
      z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
      z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
      z ^= z >> 31;
      out[i] = (z >> 32) >= threshold ? kept : 0.f;
    }
  });
  return mask;
}

torch::Tensor GroupedDropoutMask(at::IntArrayRef sizes, double p,
                                 const std::vector<uint64_t>& seeds) {
  const int64_t groups = static_cast<int64_t>(seeds.size());
  if (sizes.empty() || groups == 0 || sizes[0] % groups != 0) {
    throw std::invalid_argument("GroupedDropoutMask: rows must split into the seeds' groups");
  }
  auto mask = torch::empty(sizes, torch::kFloat32);
  const int64_t rows = sizes[0] / groups;
  std::vector<int64_t> block(sizes.begin(), sizes.end());
  block[0] = rows;
  for (int64_t g = 0; g < groups; ++g) {
    mask.narrow(0, g * rows, rows).copy_(DropoutMask(block, p, seeds[g]));
  }
  return mask;
}

uint64_t LayerSeed(uint64_t base, int layer) {
  uint64_t z = base + static_cast<uint64_t>(layer + 1) * 0x9E3779B97F4A7C15ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

EmbeddingNetImpl::EmbeddingNetImpl(const NetworkConfig& config) : config_(config) {
  const auto valid = config.Validate();
  if (!valid.ok()) throw std::invalid_argument(std::string(valid.message()));
  if (config.backbone == "vgg19" || config.backbone == "lite") {
    const bool vgg = config.backbone == "vgg19";
    int channels = 0;
    features_ = register_module("features", vgg ? MakeVggFeatures(kVgg19Layers, &channels)
                                                : MakeVggFeatures(kLiteLayers, &channels));
    const int pooled = vgg ? 7 : 4;
    avgpool_ = register_module("avgpool", nn::AdaptiveAvgPool2d(pooled));
    feature_dim_ = static_cast<int64_t>(channels) * pooled * pooled;
  } else if (config.backbone == "ring") {
    int channels = 0;
    features_ = register_module("features", MakeRingFeatures(&channels));
    polar_grid_ = PolarGrid(config.width, config.width / 2);
    feature_dim_ = 2 * static_cast<int64_t>(channels) * (config.width / 2 / 8);
  } else {  // resnet152: blocks [3, 8, 36, 3]
    conv1_ = register_module("conv1", nn::Conv2d(nn::Conv2dOptions(1, 64, 7)
                                                     .stride(2).padding(3).bias(false)));
    nn::init::kaiming_normal_(conv1_->weight, 0.0, torch::kFanOut, torch::kReLU);
    bn1_ = register_module("bn1", nn::BatchNorm2d(64));
    const int blocks[4] = {3, 8, 36, 3};
    int in = 64;
    for (int l = 0; l < 4; ++l) {
      const int planes = 64 << l;
      nn::Sequential layer;
      for (int b = 0; b < blocks[l]; ++b) {
        layer->push_back(Bottleneck(in, planes, (b == 0 && l > 0) ? 2 : 1));
        in = planes * 4;
      }
      layers_[l] = register_module("layer" + std::to_string(l + 1), layer);
    }
    avgpool_ = register_module("avgpool", nn::AdaptiveAvgPool2d(1));
    feature_dim_ = in;
  }
  fc6_ = nn::Linear(feature_dim_, config.dim);
  fc7_ = nn::Linear(config.dim, config.dim);
  // The ReLU/Dropout entries keep torchvision's indices (fc7 at 3); forward calls the
  // layers one by one so that dropout follows the explicit `stochastic` flag.
  classifier_ = register_module(
      "classifier",
      nn::Sequential(fc6_, nn::ReLU(), nn::Dropout(config.dropout), fc7_, nn::ReLU(),
                     nn::Dropout(config.dropout)));
}

torch::Tensor EmbeddingNetImpl::RingTrunk(const torch::Tensor& images) {
  namespace F = torch::nn::functional;
  const auto grid = polar_grid_.to(images.device()).expand({images.size(0), -1, -1, -1});
  auto x = F::grid_sample(images, grid, F::GridSampleFuncOptions()
                                            .mode(torch::kBilinear)
                                            .padding_mode(torch::kZeros)
                                            .align_corners(true));  // [n, 1, A, R]
  for (auto& layer : *features_) {
    if (layer.ptr()->as<nn::Conv2dImpl>() != nullptr) {
      // Azimuth wraps around: pad rows circularly (range is zero-padded by the conv).
      x = torch::cat({x.narrow(2, x.size(2) - 1, 1), x, x.narrow(2, 0, 1)}, 2);
    }
    x = layer.forward(x);
  }
  // Pool over azimuth: what remains is per channel and ring, whatever the heading.
  return torch::cat({std::get<0>(x.max(2)), x.mean(2)}, 1).flatten(1);
}

torch::Tensor EmbeddingNetImpl::Trunk(const torch::Tensor& images) {
  torch::Tensor x;
  if (config_.backbone == "ring") return RingTrunk(images);
  if (features_) {
    x = avgpool_(features_->forward(images));
  } else {
    x = torch::relu(bn1_(conv1_(images)));
    x = torch::max_pool2d(x, 3, 2, 1);
    for (auto& layer : layers_) x = layer->forward(x);
    x = avgpool_(x);
  }
  return x.flatten(1);
}

torch::Tensor EmbeddingNetImpl::HeadPre(const torch::Tensor& features) {
  return torch::relu(fc6_(features));
}

torch::Tensor EmbeddingNetImpl::HeadTail(
    torch::Tensor x, const std::function<torch::Tensor(torch::Tensor, int)>& drop) {
  x = fc7_(drop(std::move(x), 0));
  if (config_.head == "classifier") x = drop(torch::relu(x), 1);
  return x / x.norm(2, {1}, true).clamp_min(1e-12);
}

torch::Tensor EmbeddingNetImpl::ClosedFormVariance(const torch::Tensor& hidden) {
  TORCH_CHECK(HeadHasClosedFormFamilies(config_.head),
              "closed-form family variances need the projection head, got head ", config_.head);
  const double c = config_.dropout / (1.0 - config_.dropout);
  const auto& w = fc7_->weight;  // [d, h]
  const auto z = fc7_(hidden);   // z0, [n, d]
  const auto norm2 = (z * z).sum(1, true).clamp_min(1e-24);
  const auto y = z / norm2.sqrt();
  const auto h2 = hidden * hidden;  // [n, h]
  // (J Σ Jᵀ)_jj |z0|² = Σ_jj − 2 y_j (Σ y)_j + y_j² yᵀΣy, with Σ = c W diag(h²) Wᵀ:
  const auto sigma_diag = torch::matmul(h2, (w * w).t());  // Σ_jj / c
  const auto u = torch::matmul(y, w);                      // Wᵀ y, [n, h]
  const auto sigma_y = torch::matmul(h2 * u, w.t());       // (Σ y)_j / c
  const auto y_sigma_y = (h2 * u * u).sum(1, true);        // yᵀΣy / c
  const auto v = (sigma_diag - 2 * y * sigma_y + y * y * y_sigma_y) * (c / norm2);
  return v.clamp_min(0);  // exactly ≥ 0 in exact arithmetic; rounding can dip below
}

torch::Tensor EmbeddingNetImpl::HeadPost(const torch::Tensor& hidden, bool stochastic,
                                         std::optional<at::Generator> generator) {
  return HeadTail(hidden, [&](torch::Tensor x, int) {
    return FunctionalDropout(x, config_.dropout, stochastic, generator);
  });
}

torch::Tensor EmbeddingNetImpl::HeadPostSeeded(const torch::Tensor& hidden,
                                               const std::vector<uint64_t>& group_seeds) {
  return HeadTail(hidden, [&](torch::Tensor x, int layer) {
    if (config_.dropout <= 0) return x;
    std::vector<uint64_t> seeds(group_seeds.size());
    for (size_t g = 0; g < seeds.size(); ++g) seeds[g] = LayerSeed(group_seeds[g], layer);
    return x * GroupedDropoutMask(x.sizes(), config_.dropout, seeds).to(x.device());
  });
}

torch::Tensor EmbeddingNetImpl::Head(const torch::Tensor& features, bool stochastic,
                                     std::optional<at::Generator> generator) {
  return HeadPost(HeadPre(features), stochastic, generator);
}

torch::Tensor EmbeddingNetImpl::forward(const torch::Tensor& images, bool stochastic) {
  return Head(Trunk(images), stochastic);
}

int64_t TrunkParameterCount(EmbeddingNetImpl& net) {
  int64_t count = 0;
  for (const auto& item : net.named_parameters()) {
    if (item.key().rfind("classifier.", 0) != 0) count += item.value().numel();
  }
  return count;
}

}  // namespace radarplace::model
