// Images for model tests: n square w×w images of uniform noise in [0, 1), row-major,
// the same for the same seed (libtorch's generator is reseeded).
#pragma once

#include <torch/torch.h>

#include <vector>

namespace radarplace::model {

inline std::vector<float> RandomImages(int n, int w, int seed) {
  torch::manual_seed(seed);
  const torch::Tensor t = torch::rand({n, w, w});
  return std::vector<float>(t.data_ptr<float>(), t.data_ptr<float>() + t.numel());
}

}  // namespace radarplace::model
