#include "lib/model/model_folder.h"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "absl/strings/str_cat.h"
#include "lib/common/env.h"
#include "absl/strings/str_format.h"
#include "lib/common/fnv1a.h"

namespace radarplace::model {

c10::Dict<std::string, torch::Tensor> StateDict(EmbeddingNetImpl& net) {
  c10::Dict<std::string, torch::Tensor> dict;
  torch::NoGradGuard no_grad;
  for (const auto& item : net.named_parameters()) {
    dict.insert(item.key(), item.value().detach().to(torch::kCPU).contiguous());
  }
  for (const auto& item : net.named_buffers()) {
    dict.insert(item.key(), item.value().detach().to(torch::kCPU).contiguous());
  }
  return dict;
}

absl::Status SaveWeights(EmbeddingNetImpl& net, const std::string& path) {
  std::vector<char> bytes;
  try {
    bytes = torch::pickle_save(torch::IValue(StateDict(net)));
  } catch (const c10::Error& e) {
    return absl::InternalError(absl::StrCat(path, ": pickling weights failed: ", e.what()));
  }
  return Env::Default()->WriteFileAtomically(path, std::string_view(bytes.data(), bytes.size()));
}

absl::Status LoadWeights(EmbeddingNetImpl& net, const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::NotFoundError(absl::StrCat(path, ": cannot open weights"));
  std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  c10::impl::GenericDict dict(c10::StringType::get(), c10::TensorType::get());
  try {
    auto value = torch::pickle_load(bytes);
    if (!value.isGenericDict()) {
      return absl::InvalidArgumentError(absl::StrCat(path, ": expected a pickled dict"));
    }
    dict = value.toGenericDict();
  } catch (const c10::Error& e) {
    return absl::InvalidArgumentError(absl::StrCat(path, ": unreadable weights: ", e.what()));
  }
  torch::NoGradGuard no_grad;
  auto copy_into = [&](const std::string& name, torch::Tensor target) -> absl::Status {
    auto it = dict.find(name);
    if (it == dict.end()) {
      return absl::InvalidArgumentError(absl::StrCat(path, ": missing tensor '", name, "'"));
    }
    if (!it->value().isTensor()) {
      return absl::InvalidArgumentError(absl::StrCat(path, ": '", name, "' is not a tensor"));
    }
    const auto source = it->value().toTensor();
    if (source.sizes() != target.sizes()) {
      return absl::InvalidArgumentError(absl::StrCat(
          path, ": '", name, "' expected shape ", c10::str(target.sizes()), ", got ",
          c10::str(source.sizes())));
    }
    target.copy_(source);
    return absl::OkStatus();
  };
  for (auto& item : net.named_parameters()) {
    if (auto s = copy_into(item.key(), item.value()); !s.ok()) return s;
  }
  for (auto& item : net.named_buffers()) {
    if (auto s = copy_into(item.key(), item.value()); !s.ok()) return s;
  }
  return absl::OkStatus();
}

namespace {

uint64_t StateHash(EmbeddingNetImpl& net) {
  uint64_t h = kStoredChecksumBasis;
  auto mix = [&h](const void* data, size_t n) { h = Fnv1a(data, n, h); };
  const auto dict = StateDict(net);
  std::vector<std::string> names;
  for (const auto& entry : dict) names.push_back(entry.key());
  std::sort(names.begin(), names.end());
  for (const auto& name : names) {
    mix(name.data(), name.size());
    const auto t = dict.at(name);
    for (int64_t s : t.sizes()) mix(&s, sizeof(s));
    mix(t.data_ptr(), t.numel() * t.element_size());
  }
  return h;
}

std::string Hex16(uint64_t h) { return absl::StrFormat("%016x", h); }

// The id continued from the weights' state hash over the network fields.
std::string IdFromStateHash(const NetworkConfig& c, uint64_t state_hash) {
  // %.17g: every double prints to a string that reads back as itself.
  const std::string network =
      absl::StrFormat("network backbone=%s head=%s width=%d metres_per_pixel=%.17g dim=%d "
                      "dropout=%.17g", c.backbone, c.head, c.width, c.metres_per_pixel, c.dim,
                      c.dropout);
  return Hex16(Fnv1a(network.data(), network.size(), state_hash));
}

}  // namespace

std::string WeightsHash(EmbeddingNetImpl& net) {
  return Hex16(StateHash(net));
}

std::string NativeModelId(EmbeddingNetImpl& net) {
  return IdFromStateHash(net.config(), StateHash(net));
}

NetworkConfig ConfigFromInfo(const ModelInfo& info) {
  NetworkConfig config;
  config.backbone = info.backbone;
  config.width = info.width;
  config.metres_per_pixel = info.metres_per_pixel;
  config.dim = info.dim;
  config.dropout = info.dropout;
  config.head = info.head;
  return config;
}

absl::StatusOr<ModelManifest> SaveModelFolder(const std::string& dir, EmbeddingNetImpl& net,
                                              ModelManifest manifest) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return absl::InternalError(absl::StrCat(dir, ": cannot create: ", ec.message()));
  const auto& c = net.config();
  manifest.runtime = "native";
  manifest.weights_file = kWeightsFile;
  manifest.info.backbone = c.backbone;
  manifest.info.width = c.width;
  manifest.info.metres_per_pixel = c.metres_per_pixel;
  manifest.info.dim = c.dim;
  manifest.info.dropout = c.dropout;
  manifest.info.head = c.head;
  manifest.info.model_id = NativeModelId(net);
  if (auto s = SaveWeights(net, dir + "/" + kWeightsFile); !s.ok()) return s;
  if (auto s = WriteManifest(dir, manifest); !s.ok()) return s;
  return manifest;
}

absl::StatusOr<EmbeddingNet> LoadNativeNetwork(const std::string& dir,
                                               const ModelManifest& manifest,
                                               std::string* weights_hash) {
  const NetworkConfig config = ConfigFromInfo(manifest.info);
  if (auto s = config.Validate(); !s.ok()) {
    return absl::InvalidArgumentError(absl::StrCat(dir, "/", kManifestFile, ": ", s.message()));
  }
  EmbeddingNet net(config);
  if (auto s = LoadWeights(*net, dir + "/" + manifest.weights_file); !s.ok()) return s;
  // One pass over the weights gives both the id to check and the weights' own hash.
  const uint64_t state_hash = StateHash(*net);
  const std::string id = IdFromStateHash(net->config(), state_hash);
  if (id != manifest.info.model_id) {
    return absl::InvalidArgumentError(absl::StrCat(
        dir, "/", kManifestFile, ": model_id ", manifest.info.model_id, " is not this folder's: ",
        manifest.weights_file, " read as its backbone, head, width, metres_per_pixel, dim and "
        "dropout say is model ", id, " (a folder changed after it was written is another "
        "model; train it, or save the network anew, instead of editing it)"));
  }
  if (weights_hash != nullptr) *weights_hash = Hex16(state_hash);
  net->eval();
  return net;
}

}  // namespace radarplace::model
