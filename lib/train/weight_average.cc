#include "lib/train/weight_average.h"

#include <algorithm>

#include "absl/strings/str_cat.h"

namespace radarplace::train {

WeightAverage::WeightAverage(model::EmbeddingNetImpl& net, double decay) : decay_(decay) {
  torch::NoGradGuard no_grad;
  for (const torch::Tensor& p : net.parameters()) average_.push_back(p.detach().clone());
}

double WeightAverage::DecayOfNextUpdate() const {
  const double t = static_cast<double>(updates_ + 1);
  return std::min(decay_, (1.0 + t) / (10.0 + t));
}

void WeightAverage::Update(model::EmbeddingNetImpl& net) {
  torch::NoGradGuard no_grad;
  const double d = DecayOfNextUpdate();
  const std::vector<torch::Tensor> params = net.parameters();
  for (size_t k = 0; k < params.size(); ++k) {
    average_[k].mul_(d).add_(params[k].detach().to(average_[k].device()), 1.0 - d);
  }
  ++updates_;
}

void WeightAverage::Swap(model::EmbeddingNetImpl& net) {
  torch::NoGradGuard no_grad;
  std::vector<torch::Tensor> params = net.parameters();
  for (size_t k = 0; k < params.size(); ++k) {
    torch::Tensor held = params[k].detach().clone();
    params[k].copy_(average_[k]);
    average_[k].copy_(held);
  }
}

absl::Status WeightAverage::Save(const std::string& path) const {
  std::vector<torch::Tensor> record = average_;
  record.push_back(torch::tensor({updates_}, torch::kInt64));
  try {
    torch::save(record, path);
  } catch (const c10::Error& e) {
    return absl::InternalError(absl::StrCat(path, ": ", e.what_without_backtrace()));
  }
  return absl::OkStatus();
}

absl::Status WeightAverage::Load(const std::string& path) {
  std::vector<torch::Tensor> record;
  try {
    torch::load(record, path);
  } catch (const c10::Error& e) {
    return absl::InvalidArgumentError(absl::StrCat(path, ": ", e.what_without_backtrace()));
  }
  if (record.size() != average_.size() + 1) {
    return absl::InvalidArgumentError(absl::StrCat(path, ": expected ", average_.size(),
                                                   " averaged tensors and a count, got ",
                                                   record.size(), " tensors"));
  }
  for (size_t k = 0; k < average_.size(); ++k) {
    if (!record[k].sizes().equals(average_[k].sizes())) {
      return absl::InvalidArgumentError(absl::StrCat(path, ": tensor ", k, " has shape ",
                                                     c10::str(record[k].sizes()), ", the network's ",
                                                     c10::str(average_[k].sizes())));
    }
  }
  const torch::Tensor& count = record.back();
  if (count.numel() != 1 || count.scalar_type() != torch::kInt64 || count.item<int64_t>() < 0) {
    return absl::InvalidArgumentError(absl::StrCat(path, ": the last tensor is not an update count"));
  }
  updates_ = count.item<int64_t>();
  torch::NoGradGuard no_grad;
  for (size_t k = 0; k < average_.size(); ++k) average_[k].copy_(record[k]);
  return absl::OkStatus();
}

}  // namespace radarplace::train
