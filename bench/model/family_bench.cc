// Cost of an MC-dropout family (T=24) over one deterministic pass through the Embedder,
// same model, same run; and the paper preset's embedding time on this CPU.
//
//   family_bench [--threads N] [--reps R] [--paper]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "lib/model/embedder.h"
#include "lib/model/model_folder.h"
#include "lib/model/networks.h"

namespace {

using namespace radarplace::model;

template <typename F>
double Median(int reps, F&& f) {
  std::vector<double> t;
  for (int i = 0; i < reps; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    t.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  std::sort(t.begin(), t.end());
  return t[t.size() / 2];
}

void Compare(const std::string& label, const NetworkConfig& config, int n, int reps, int threads) {
  const std::string dir = "/tmp/radarplace_family_bench_" + config.backbone;
  EmbeddingNet net(config);
  if (!SaveModelFolder(dir, *net, {}).ok()) std::abort();
  auto embedder = LoadEmbedder(dir, {.threads = threads});
  if (!embedder.ok()) std::abort();
  std::vector<float> images(static_cast<size_t>(n) * config.width * config.width);
  for (size_t i = 0; i < images.size(); ++i) images[i] = static_cast<float>((i * 2654435761u) % 1000) / 1000.f;
  auto& e = **embedder;
  (void)e.Embed(images.data(), n, {.deterministic_only = true});  // warm-up
  // Alternate the two so that load from other processes affects both alike.
  std::vector<double> dets, fams;
  for (int r = 0; r < reps; ++r) {
    dets.push_back(Median(1, [&] { (void)e.Embed(images.data(), n, {.deterministic_only = true}); }));
    fams.push_back(Median(1, [&] { (void)e.Embed(images.data(), n, {.samples = 24}); }));
  }
  std::sort(dets.begin(), dets.end());
  std::sort(fams.begin(), fams.end());
  const double det = dets[reps / 2], fam = fams[reps / 2];

  std::printf("%s, %d images, %d threads, median of %d\n", label.c_str(), n, threads, reps);
  std::printf("  deterministic pass   %9.2f ms  (%.2f ms/image)\n", det * 1e3, det * 1e3 / n);
  std::printf("  T=24 family          %9.2f ms  (%.2f ms/image)\n", fam * 1e3, fam * 1e3 / n);
  std::printf("  ratio family/deterministic  %.3fx  (target < 1.2x)\n", fam / det);
  std::printf("  (fastest: deterministic %.2f ms, family %.2f ms, ratio %.3fx)\n", dets[0] * 1e3,
              fams[0] * 1e3, fams[0] / dets[0]);
  std::filesystem::remove_all(dir);
}

}  // namespace

int main(int argc, char** argv) {
  int threads = 2, reps = 9;
  bool paper = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--threads" && i + 1 < argc) threads = std::atoi(argv[++i]);
    else if (a == "--reps" && i + 1 < argc) reps = std::atoi(argv[++i]);
    else if (a == "--paper") paper = true;
    else {
      std::fprintf(stderr, "usage: family_bench [--threads N] [--reps R] [--paper]\n");
      return 2;
    }
  }
  NetworkConfig lite;
  Compare("lite (W=128, d=256)", lite, 16, reps, threads);
  if (paper) {
    NetworkConfig vgg;
    vgg.backbone = "vgg19";
    vgg.width = 256;
    vgg.metres_per_pixel = 0.5;
    vgg.dim = 4096;
    Compare("paper (VGG-19, W=256, d=4096)", vgg, 1, std::max(3, reps / 3), threads);
  }
  return 0;
}
