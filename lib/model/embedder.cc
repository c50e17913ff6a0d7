// Embedder implementations: the native C++ network (model.json runtime "native") and a
// scripted TorchScript module exposing trunk() and head() (runtime "torchscript").
#include "lib/model/embedder.h"

#include <algorithm>
#include <cstring>
#include <thread>

#include <torch/script.h>

#include "absl/strings/str_cat.h"
#include "lib/common/fnv1a.h"
#include "lib/model/composite_embedder.h"
#include "lib/model/model_folder.h"
#include "lib/model/model_manifest.h"
#include "lib/model/network_config.h"
#include "lib/model/tensor_memory_pool.h"

namespace radarplace::model {
namespace {

// Images per trunk call: bounds activation memory (VGG-19 at W=256 needs ~40 MB/image).
constexpr int kChunk = 16;

absl::StatusOr<torch::Device> ParseDevice(const std::string& device) {
  if (device == "cpu") return torch::Device(torch::kCPU);
  if (device == "cuda") {
    if (!torch::cuda::is_available()) {
      return absl::FailedPreconditionError(
          "device cuda requested but this libtorch has no CUDA device available");
    }
    return torch::Device(torch::kCUDA);
  }
  return absl::InvalidArgumentError(absl::StrCat("device: expected cpu or cuda, got '", device, "'"));
}

void ApplyThreads(int threads) {
  const int n = threads > 0 ? threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  if (torch::get_num_threads() != n) torch::set_num_threads(n);
}

void CopyRow(const torch::Tensor& matrix, int64_t row, std::vector<float>* out) {
  const auto r = matrix[row].contiguous();
  out->assign(r.data_ptr<float>(), r.data_ptr<float>() + r.numel());
}

// Per-dimension mean and population variance (÷T) of T samples of d floats. A plain
// loop: these reductions are tiny, and libtorch's parallel kernels cost more in thread
// wake-ups than they save here (measured: ~10 ms vs ~0.1 ms for 16×24×256).
void FamilyStatistics(const float* samples, int t_count, int d, EmbeddingFamily* f) {
  f->mean.assign(d, 0.f);
  f->variance.assign(d, 0.f);
  std::vector<double> sum(d, 0.0), sum_sq(d, 0.0);
  for (int t = 0; t < t_count; ++t) {
    const float* row = samples + static_cast<size_t>(t) * d;
    for (int k = 0; k < d; ++k) sum[k] += row[k];
  }
  for (int k = 0; k < d; ++k) sum[k] /= t_count;
  for (int t = 0; t < t_count; ++t) {
    const float* row = samples + static_cast<size_t>(t) * d;
    for (int k = 0; k < d; ++k) {
      const double e = row[k] - sum[k];
      sum_sq[k] += e * e;
    }
  }
  for (int k = 0; k < d; ++k) {
    f->mean[k] = static_cast<float>(sum[k]);
    f->variance[k] = static_cast<float>(sum_sq[k] / t_count);
  }
  f->samples = t_count;
}

// Shared MC-dropout bookkeeping: given a way to compute the trunk features, the
// deterministic embedding and T stochastic samples of a chunk, fill the families.
class EmbedderBase : public Embedder {
 public:
  // `mask_key` names what seeds each image's dropout masks (with the image's bytes);
  // empty: the model id.
  EmbedderBase(ModelInfo info, torch::Device device, const std::string& mask_key = "")
      : info_(std::move(info)), device_(device),
        mask_basis_(mask_key.empty() ? Fnv1a(info_.model_id.data(), info_.model_id.size())
                                     : Fnv1a(mask_key.data(), mask_key.size())) {}
  const ModelInfo& info() const override { return info_; }

  absl::StatusOr<std::vector<EmbeddingFamily>> Embed(const float* images, int n,
                                                     const EmbedOptions& options) override {
    if (n < 0) return absl::InvalidArgumentError(absl::StrCat("Embed: n must be >= 0, got ", n));
    if (n > 0 && images == nullptr) return absl::InvalidArgumentError("Embed: images is null");
    auto closed_form = UsesClosedForm(info_, options);
    if (!closed_form.ok()) return closed_form.status();
    const int samples = *closed_form ? 0
                        : options.samples > 0 ? options.samples
                                              : info_.default_samples;
    const int w = info_.width;
    std::vector<EmbeddingFamily> families(n);
    std::optional<at::Generator> generator;
    if (options.seed != 0) generator = at::make_generator<at::CPUGeneratorImpl>(options.seed);
    const size_t pixels = static_cast<size_t>(w) * w;
    try {
      c10::InferenceMode inference;
      for (int start = 0; start < n; start += kChunk) {
        const int count = std::min(kChunk, n - start);
        auto x = torch::from_blob(const_cast<float*>(images) + static_cast<size_t>(start) * w * w,
                                  {count, 1, w, w}, torch::kFloat32)
                     .to(device_);
        std::vector<uint64_t> image_seeds;
        if (options.seed == 0 && !*closed_form) {  // closed form draws no masks
          for (int i = 0; i < count; ++i) {
            image_seeds.push_back(Fnv1a(images + (start + i) * pixels, pixels * sizeof(float),
                                        mask_basis_));
          }
        }
        torch::Tensor det, stoch, variance;
        if (*closed_form) {
          if (auto s = RunClosedForm(x, &det, &variance); !s.ok()) return s;
          variance = variance.to(torch::kCPU).contiguous();
        } else {
          Run(x, options.deterministic_only ? 0 : samples, generator, image_seeds, &det, &stoch);
        }
        det = det.to(torch::kCPU).contiguous();
        if (stoch.defined()) stoch = stoch.to(torch::kCPU).contiguous();
        for (int i = 0; i < count; ++i) {
          auto& f = families[start + i];
          CopyRow(det, i, &f.deterministic);
          if (*closed_form) {
            f.mean = f.deterministic;
            CopyRow(variance, i, &f.variance);
            f.samples = 0;
          } else if (stoch.defined()) {
            FamilyStatistics(stoch.data_ptr<float>() + static_cast<size_t>(i) * samples * stoch.size(1),
                             samples, static_cast<int>(stoch.size(1)), &f);
          }
        }
      }
    } catch (const c10::Error& e) {
      return absl::InternalError(absl::StrCat("Embed failed: ", e.what_without_backtrace()));
    }
    return families;
  }

 protected:
  // det: [n, d] deterministic embeddings; stoch (when samples > 0): [n·T, d], sample t of
  // image i at row i·T + t. Both L2-normalised. Non-empty `image_seeds` (one per image)
  // fix each image's dropout masks; else masks come from `generator` or the global RNG.
  virtual void Run(const torch::Tensor& x, int samples, std::optional<at::Generator> generator,
                   const std::vector<uint64_t>& image_seeds, torch::Tensor* det,
                   torch::Tensor* stoch) = 0;
  // det: [n, d] deterministic embeddings (the families' centres); variance: [n, d], the
  // closed-form variances (EmbeddingNetImpl::ClosedFormVariance).
  virtual absl::Status RunClosedForm(const torch::Tensor& x, torch::Tensor* det,
                                     torch::Tensor* variance) = 0;

  ModelInfo info_;
  torch::Device device_;
  const uint64_t mask_basis_;
};

class NativeEmbedder : public EmbedderBase {
 public:
  // Masks are seeded by the hash of the weights alone (`weights_hash`, WeightsHash), not
  // by the id (which also covers the network's fields), so one set of weights draws the
  // same masks whatever its id.
  NativeEmbedder(ModelInfo info, torch::Device device, EmbeddingNet net,
                 const std::string& weights_hash)
      : EmbedderBase(std::move(info), device, weights_hash), net_(std::move(net)) {
    net_->to(device_);
    net_->eval();
  }

 protected:
  void Run(const torch::Tensor& x, int samples, std::optional<at::Generator> generator,
           const std::vector<uint64_t>& image_seeds, torch::Tensor* det,
           torch::Tensor* stoch) override {
    // fc6 sits before the first dropout, so it is shared by all T samples too.
    const auto hidden = net_->HeadPre(net_->Trunk(x));
    *det = net_->HeadPost(hidden, false);
    if (samples > 0) {
      const auto repeated = hidden.repeat_interleave(samples, 0);
      *stoch = image_seeds.empty() ? net_->HeadPost(repeated, true, generator)
                                   : net_->HeadPostSeeded(repeated, image_seeds);
    }
  }

  absl::Status RunClosedForm(const torch::Tensor& x, torch::Tensor* det,
                             torch::Tensor* variance) override {
    if (!HeadHasClosedFormFamilies(info_.head)) {
      return absl::FailedPreconditionError(absl::StrCat(
          "model ", info_.model_id, ": closed-form families need the projection head, got head ",
          info_.head));
    }
    const auto hidden = net_->HeadPre(net_->Trunk(x));
    *det = net_->HeadPost(hidden, false);
    *variance = net_->ClosedFormVariance(hidden);
    return absl::OkStatus();
  }

 private:
  EmbeddingNet net_;
};

// Convention (docs/model-format.md): trunk(x: Tensor[n,1,W,W]) -> Tensor[n,F];
// head(features: Tensor[n,F], stochastic: bool) -> Tensor[n,d]. Outputs are
// L2-normalised here whether or not the module already does it. Seeds are not applied
// (the module draws masks from libtorch's global RNG), so its families vary per call.
class ScriptedEmbedder : public EmbedderBase {
 public:
  ScriptedEmbedder(ModelInfo info, torch::Device device, torch::jit::Module module)
      : EmbedderBase(std::move(info), device), module_(std::move(module)) {
    module_.to(device_);
    module_.eval();
  }

 protected:
  // The module's head is opaque, so its dropout cannot be followed through it.
  absl::Status RunClosedForm(const torch::Tensor&, torch::Tensor*, torch::Tensor*) override {
    return absl::FailedPreconditionError(absl::StrCat(
        "model ", info_.model_id,
        ": closed-form families need a native projection-head network, this is TorchScript"));
  }

  void Run(const torch::Tensor& x, int samples, std::optional<at::Generator>,
           const std::vector<uint64_t>&, torch::Tensor* det, torch::Tensor* stoch) override {
    const auto features = module_.get_method("trunk")({x}).toTensor();
    auto head = module_.get_method("head");
    *det = Normalise(head({features, false}).toTensor());
    if (samples > 0) {
      *stoch = Normalise(head({features.repeat_interleave(samples, 0), true}).toTensor());
    }
  }

 private:
  static torch::Tensor Normalise(const torch::Tensor& x) {
    return x / x.norm(2, {1}, true).clamp_min(1e-12);
  }
  torch::jit::Module module_;
};

}  // namespace

absl::StatusOr<bool> UsesClosedForm(const ModelInfo& info, const EmbedOptions& options) {
  if (options.closed_form && options.samples > 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        "closed-form families take no dropout samples: expected samples 0, got ",
        options.samples));
  }
  if (options.deterministic_only) return false;
  return options.closed_form || (options.samples == 0 && info.families == "closed_form");
}

absl::StatusOr<std::unique_ptr<Embedder>> LoadEmbedder(const std::string& model_dir,
                                                       const RuntimeOptions& options) {
  auto manifest = ReadManifest(model_dir);
  if (!manifest.ok()) return manifest.status();
  auto device = ParseDevice(options.device);
  if (!device.ok()) return device.status();
  ApplyThreads(options.threads);
  // Embedding batches reuse the same activation buffers; keep some of them free.
  EnsureTensorMemoryPool(kEmbeddingTensorPoolMiB);
  if (manifest->runtime == "composite") {
    return LoadCompositeEmbedder(model_dir, *manifest, options);
  }
  if (manifest->runtime == "native") {
    std::string weights_hash;
    auto net = LoadNativeNetwork(model_dir, *manifest, &weights_hash);
    if (!net.ok()) return net.status();
    return std::unique_ptr<Embedder>(
        new NativeEmbedder(manifest->info, *device, std::move(*net), weights_hash));
  }
  const std::string path = model_dir + "/" + manifest->torchscript_file;
  torch::jit::Module module;
  try {
    module = torch::jit::load(path);
  } catch (const c10::Error& e) {
    return absl::InvalidArgumentError(
        absl::StrCat(path, ": cannot load TorchScript: ", e.what_without_backtrace()));
  }
  for (const char* method : {"trunk", "head"}) {
    if (!module.find_method(method)) {
      return absl::InvalidArgumentError(absl::StrCat(
          path, ": TorchScript module lacks method '", method,
          "' (expected trunk(x) and head(features, stochastic); see docs/model-format.md)"));
    }
  }
  return std::unique_ptr<Embedder>(
      new ScriptedEmbedder(manifest->info, *device, std::move(module)));
}

}  // namespace radarplace::model
