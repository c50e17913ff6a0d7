// Cost of an MC-dropout family (T = the models' default, 48) and of a closed-form family
// (projection head) over one deterministic pass through the Embedder, same model, same run; what a query scan costs at the views the
// query search embeds (1 view; 2 headings; 2 headings × 3 lateral views, the shipped
// model's), side by side; and the paper preset's embedding time on this CPU.
//
//   family_bench [--threads N] [--reps R] [--paper]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "lib/common/arg_parser.h"
#include "lib/model/embedder.h"
#include "lib/model/model_folder.h"
#include "lib/model/network_config.h"
#include "lib/model/networks.h"
#include "lib/radar/query_views.h"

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
  std::vector<double> dets, fams, closed;
  const bool projection = config.head == "projection";
  for (int r = 0; r < reps; ++r) {
    dets.push_back(Median(1, [&] { (void)e.Embed(images.data(), n, {.deterministic_only = true}); }));
    fams.push_back(Median(1, [&] { (void)e.Embed(images.data(), n, {.samples = ModelInfo{}.default_samples}); }));
    if (projection) {
      closed.push_back(Median(1, [&] { (void)e.Embed(images.data(), n, {.closed_form = true}); }));
    }
  }
  std::sort(dets.begin(), dets.end());
  std::sort(fams.begin(), fams.end());
  std::sort(closed.begin(), closed.end());
  const double det = dets[reps / 2], fam = fams[reps / 2];

  std::printf("%s, %d images, %d threads, median of %d\n", label.c_str(), n, threads, reps);
  std::printf("  deterministic pass   %9.2f ms  (%.2f ms/image)\n", det * 1e3, det * 1e3 / n);
  std::printf("  T=%-2d family          %9.2f ms  (%.2f ms/image)\n", ModelInfo{}.default_samples, fam * 1e3,
              fam * 1e3 / n);
  std::printf("  ratio family/deterministic  %.3fx  (target < 1.2x)\n", fam / det);
  if (projection) {
    const double cf = closed[reps / 2];
    std::printf("  closed-form family   %9.2f ms  (%.2f ms/image), %.3fx deterministic, %.3fx T=%d\n",
                cf * 1e3, cf * 1e3 / n, cf / det, cf / fam, ModelInfo{}.default_samples);
  }
  std::printf("  (fastest: deterministic %.2f ms, family %.2f ms, ratio %.3fx)\n", dets[0] * 1e3,
              fams[0] * 1e3, fams[0] / dets[0]);
  std::filesystem::remove_all(dir);
}

// One query scan's embedding at each query search: the views rendered from the as-driven
// image (lib/radar/query_views.h, as the embedding service does) and their families.
void CompareQueryViews(const NetworkConfig& config, int scans, int reps, int threads) {
  const std::string dir = "/tmp/radarplace_family_bench_views";
  EmbeddingNet net(config);
  if (!SaveModelFolder(dir, *net, {}).ok()) std::abort();
  auto embedder = LoadEmbedder(dir, {.threads = threads});
  if (!embedder.ok()) std::abort();
  const int w = config.width;
  const size_t pixels = static_cast<size_t>(w) * w;
  std::vector<float> scan(pixels);
  for (size_t i = 0; i < pixels; ++i) scan[i] = static_cast<float>((i * 2654435761u) % 1000) / 1000.f;
  struct Search { const char* name; radarplace::radar::QuerySearch search; };
  const Search searches[] = {{"1 view (as driven)", {1, 0.0}},
                             {"2 views (2 headings)", {2, 0.0}},
                             {"6 views (2 headings, lateral 3.5 m)", {2, 3.5}}};
  std::vector<std::vector<double>> times(3);
  auto& e = **embedder;
  for (int r = 0; r <= reps; ++r) {  // round 0 warms up; alternating rounds share the load
    for (int s = 0; s < 3; ++s) {
      const auto views = radarplace::radar::QueryViews(searches[s].search, config.metres_per_pixel);
      std::vector<float> images(views.size() * pixels * scans);
      const double t = Median(1, [&] {
        for (int k = 0; k < scans; ++k) {
          radarplace::radar::RenderQueryViews(scan.data(), w, views,
                                              images.data() + k * views.size() * pixels);
        }
        (void)e.Embed(images.data(), static_cast<int>(views.size()) * scans, {});
      });
      if (r > 0) times[s].push_back(t);
    }
  }
  std::printf("query scans at each query search, %d scans per call, T=%d, %d threads, median of %d\n",
              scans, ModelInfo{}.default_samples, threads, reps);
  std::vector<double> med(3);
  for (int s = 0; s < 3; ++s) {
    std::sort(times[s].begin(), times[s].end());
    med[s] = times[s][times[s].size() / 2];
  }
  for (int s = 0; s < 3; ++s) {
    std::printf("  %-38s %8.2f ms/scan  %.2fx of 2 views\n", searches[s].name, med[s] * 1e3 / scans,
                med[s] / med[1]);
  }
  std::filesystem::remove_all(dir);
}

}  // namespace

int main(int argc, char** argv) {
  radarplace::ArgParser parser(
      "family_bench",
      "Cost of an MC-dropout family (the default T) and of a closed-form family over one "
      "deterministic pass, same run.");
  parser.Option("threads", "N", "libtorch intra-op threads", "2")
      .Option("reps", "N", "timed repetitions per side", "9")
      .Flag("paper", "also time the paper preset (VGG-19, W=256, d=4096)");
  if (auto exit_code = parser.ParseOrExitCode(std::vector<std::string>(argv + 1, argv + argc))) {
    return *exit_code;
  }
  const auto threads_arg = parser.GetInt("threads");
  const auto reps_arg = parser.GetInt("reps");
  for (const auto* value : {&threads_arg, &reps_arg}) {
    if (!value->ok()) {
      std::fprintf(stderr, "%s\n", std::string(value->status().message()).c_str());
      return 2;
    }
  }
  const int threads = static_cast<int>(*threads_arg);
  const int reps = static_cast<int>(*reps_arg);
  const bool paper = parser.GetBool("paper");
  NetworkConfig lite;
  Compare("lite (W=128, d=256)", lite, 16, reps, threads);
  NetworkConfig shipped = lite;  // the shipped model's head
  shipped.head = "projection";
  Compare("lite, projection head (W=128, d=256)", shipped, 16, reps, threads);
  CompareQueryViews(shipped, 4, reps, threads);
  if (paper) {
    const NetworkConfig vgg = radarplace::model::PresetConfig("paper").value();
    Compare("paper (VGG-19, W=256, d=4096)", vgg, 1, std::max(3, reps / 3), threads);
  }
  return 0;
}
