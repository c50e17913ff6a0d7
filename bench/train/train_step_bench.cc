// One training step (forward of 2m images, instance loss, backward, Adam) of the lite
// model in C++, side by side with the same model and step in PyTorch
// (python/bench_train_step.py) at the same thread count; optionally the paper preset.
//
//   train_step_bench [--threads N] [--steps S] [--paper]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include "lib/common/arg_parser.h"
#include "lib/model/network_config.h"
#include "lib/model/networks.h"
#include "lib/train/instance_loss.h"

namespace {

using radarplace::model::EmbeddingNet;
using radarplace::model::NetworkConfig;

double MedianStepSeconds(const NetworkConfig& config, int batch, int steps, int warmup) {
  torch::manual_seed(1);
  EmbeddingNet net(config);
  net->train();
  torch::optim::Adam optimizer(net->parameters(), torch::optim::AdamOptions(3e-4));
  const auto x = torch::rand({2 * batch, 1, config.width, config.width});
  std::vector<double> times;
  for (int i = 0; i < warmup + steps; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    auto loss = radarplace::train::InstanceLoss(net->forward(x, true));
    optimizer.zero_grad();
    loss.backward();
    optimizer.step();
    const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (i >= warmup) times.push_back(dt);
  }
  std::sort(times.begin(), times.end());
  return times[times.size() / 2];
}

double PythonImagesPerSecond(int threads, int steps) {
  const std::string cmd = std::string("/usr/bin/python3 ") + RADARPLACE_SOURCE_DIR +
                          "/python/bench_train_step.py --threads " + std::to_string(threads) +
                          " --steps " + std::to_string(steps);
  std::unique_ptr<FILE, int (*)(FILE*)> pipe(popen(cmd.c_str(), "r"), pclose);
  if (!pipe) return 0;
  char line[256];
  double value = 0;
  while (std::fgets(line, sizeof line, pipe.get())) std::sscanf(line, "images_per_s %lf", &value);
  return value;
}

}  // namespace

int main(int argc, char** argv) {
  radarplace::ArgParser parser(
      "train_step_bench", "One lite training step in C++ libtorch vs the same step in PyTorch.");
  parser.Option("threads", "N", "libtorch intra-op threads", "2")
      .Option("steps", "N", "timed training steps per round", "10")
      .Flag("paper", "also time the paper preset (VGG-19, W=256, d=4096)");
  if (auto exit_code = parser.ParseOrExitCode(std::vector<std::string>(argv + 1, argv + argc))) {
    return *exit_code;
  }
  const auto threads_arg = parser.GetInt("threads");
  const auto steps_arg = parser.GetInt("steps");
  for (const auto* value : {&threads_arg, &steps_arg}) {
    if (!value->ok()) {
      std::fprintf(stderr, "%s\n", std::string(value->status().message()).c_str());
      return 2;
    }
  }
  const int threads = static_cast<int>(*threads_arg);
  const int steps = static_cast<int>(*steps_arg);
  const bool paper = parser.GetBool("paper");
  torch::set_num_threads(threads);
  const int batch = 12;
  NetworkConfig lite;  // lite preset: W=128, d=256
  // Alternate C++ and Python rounds and keep each side's best, so that load from other
  // processes on a shared machine does not favour whichever ran in a quiet moment.
  double cpp_step = 1e9, py_rate = 0;
  for (int round = 0; round < 2; ++round) {
    cpp_step = std::min(cpp_step, MedianStepSeconds(lite, batch, steps, 2));
    py_rate = std::max(py_rate, PythonImagesPerSecond(threads, steps));
  }
  const double cpp_rate = 2 * batch / cpp_step;
  std::printf("lite training step (batch %d = %d images, W=128, d=256, %d threads, median of %d, best of 2 alternating rounds)\n",
              batch, 2 * batch, threads, steps);
  std::printf("  C++ libtorch  %8.1f images/s  (%.3f s/step)\n", cpp_rate, cpp_step);
  std::printf("  PyTorch       %8.1f images/s\n", py_rate);
  if (py_rate > 0) std::printf("  ratio C++/PyTorch  %.2fx\n", cpp_rate / py_rate);
  if (paper) {
    const NetworkConfig vgg = radarplace::model::PresetConfig("paper").value();
    const double s = MedianStepSeconds(vgg, batch, 1, 0);  // one cold step: minutes on a CPU
    std::printf("paper preset training step (VGG-19, W=256, d=4096, batch %d): %.1f s "
                "(%.2f images/s)\n", batch, s, 2 * batch / s);
  }
  return 0;
}
