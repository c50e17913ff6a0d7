// Proves that vgg19 and resnet152 are torchvision's architectures: dumps every
// parameter/buffer name and shape and the trunk output at W=256, then runs
// python/check_architecture.py, which compares them with torchvision (1-channel input).
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

#include "lib/model/networks.h"

int main(int argc, char** argv) {
  using radarplace::model::EmbeddingNet;
  using radarplace::model::NetworkConfig;
  const std::string dump = argc > 1 ? argv[1] : "/tmp/radarplace_architecture_dump.txt";
  std::ofstream out(dump);
  for (const char* backbone : {"vgg19", "resnet152"}) {
    NetworkConfig config;
    config.backbone = backbone;
    config.width = 256;
    config.metres_per_pixel = 0.5;
    config.dim = 4096;
    EmbeddingNet net(config);
    net->eval();
    auto write = [&](const std::string& name, const torch::Tensor& t) {
      std::string shape;
      for (int64_t d : t.sizes()) shape += (shape.empty() ? "" : "x") + std::to_string(d);
      out << backbone << " " << name << " " << (shape.empty() ? "scalar" : shape) << "\n";
    };
    for (const auto& p : net->named_parameters()) write(p.key(), p.value());
    for (const auto& b : net->named_buffers()) write(b.key(), b.value());
    torch::NoGradGuard no_grad;
    write("@trunk_output", net->Trunk(torch::zeros({1, 1, 256, 256})));
    std::printf("%s: %lld trunk parameters, feature dim %lld\n", backbone,
                static_cast<long long>(radarplace::model::TrunkParameterCount(*net)),
                static_cast<long long>(net->feature_dim()));
  }
  out.close();
  const std::string cmd = std::string("/usr/bin/python3 ") + RADARPLACE_SOURCE_DIR +
                          "/python/check_architecture.py " + dump;
  return std::system(cmd.c_str()) == 0 ? 0 : 1;
}
