// One training step (forward of 2m images, instance loss, backward, Adam) of the lite
// model in C++, side by side with the same model and step in PyTorch
// (python/bench_train_step.py) at the same thread count; optionally the paper preset.
// C++ runs twice: as `radarplace train` runs (the tensor memory pool it installs, and
// OpenMP workers that sleep when idle, lib/common/openmp_wait.h), and with libtorch's
// defaults, to show what the two are worth; PyTorch runs as a researcher would run it, and
// once given both treatments by hand (glibc told to keep freed memory, OMP_WAIT_POLICY).
//
//   train_step_bench [--threads N] [--steps S] [--paper]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include <unistd.h>

#include "lib/common/arg_parser.h"
#include "lib/model/network_config.h"
#include "lib/model/networks.h"
#include "lib/model/tensor_memory_pool.h"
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

// Runs `command` and returns the value of its `images_per_s` line (0 when it printed none).
double ChildImagesPerSecond(const std::string& command) {
  std::unique_ptr<FILE, int (*)(FILE*)> pipe(popen(command.c_str(), "r"), pclose);
  if (!pipe) return 0;
  char line[256];
  double value = 0;
  while (std::fgets(line, sizeof line, pipe.get())) std::sscanf(line, "images_per_s %lf", &value);
  return value;
}

// One contender of the comparison, each measured in a process of its own so that the
// allocator one installs cannot help or hinder another.
struct Contender {
  const char* label;
  std::string command;
  double best_rate = 0;
};

}  // namespace

int main(int argc, char** argv) {
  radarplace::ArgParser parser(
      "train_step_bench", "One lite training step in C++ libtorch vs the same step in PyTorch.");
  parser.Option("threads", "N", "libtorch intra-op threads", "2")
      .Option("steps", "N", "timed training steps per round", "10")
      .Flag("paper", "also time the paper preset (VGG-19, W=256, d=4096)")
      .Option("child", "ALLOCATOR", "internal: time C++ steps alone with 'pool' or 'default'", "");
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
  if (const std::string child = parser.Get("child"); !child.empty()) {
    if (child == "pool") {
      radarplace::model::EnsureTensorMemoryPool(radarplace::model::kTrainingTensorPoolMiB);
    }
    std::printf("images_per_s %.3f\n", 2 * batch / MedianStepSeconds(lite, batch, steps, 2));
    return 0;
  }
  const std::string flags = " --threads " + std::to_string(threads) + " --steps " +
                            std::to_string(steps);
  const std::string self = "/proc/" + std::to_string(getpid()) + "/exe";
  const std::string python =
      std::string("/usr/bin/python3 ") + RADARPLACE_SOURCE_DIR + "/python/bench_train_step.py";
  std::vector<Contender> contenders = {
      {"C++, memory pool, passive OpenMP (as radarplace trains)",
       "RADARPLACE_TENSOR_POOL_MB= OMP_WAIT_POLICY=PASSIVE " + self + " --child pool" + flags},
      {"C++, libtorch's allocator and OpenMP defaults",
       "env -u OMP_WAIT_POLICY " + self + " --child default" + flags},
      {"PyTorch from Python (as a researcher runs it)", "env -u OMP_WAIT_POLICY " + python + flags},
      {"PyTorch, glibc keeping freed memory, passive OpenMP",
       "MALLOC_MMAP_THRESHOLD_=33554432 MALLOC_TRIM_THRESHOLD_=17179869184 "
       "OMP_WAIT_POLICY=PASSIVE " + python + flags},
  };
  // Alternate the contenders round by round and keep each one's best, so that load from
  // other processes on a shared machine does not favour whichever ran in a quiet moment.
  for (int round = 0; round < 2; ++round) {
    for (auto& c : contenders) c.best_rate = std::max(c.best_rate, ChildImagesPerSecond(c.command));
  }
  std::printf("lite training step (batch %d = %d images, W=128, d=256, %d threads, median of %d "
              "steps, best of 2 alternating rounds, one process each)\n",
              batch, 2 * batch, threads, steps);
  const double pytorch = contenders[2].best_rate;
  for (const auto& c : contenders) {
    std::printf("  %-54s %8.1f images/s", c.label, c.best_rate);
    if (pytorch > 0) std::printf("  %.2fx PyTorch", c.best_rate / pytorch);
    std::printf("\n");
  }
  if (paper) {
    const NetworkConfig vgg = radarplace::model::PresetConfig("paper").value();
    radarplace::model::EnsureTensorMemoryPool(radarplace::model::kTrainingTensorPoolMiB);
    // One warm-up step fills the pool, then one timed step: minutes on a CPU.
    const double s = MedianStepSeconds(vgg, batch, 1, 1);
    std::printf("paper preset training step (VGG-19, W=256, d=4096, batch %d, tensor memory "
                "pool): %.1f s (%.2f images/s)\n", batch, s, 2 * batch / s);
  }
  return 0;
}
