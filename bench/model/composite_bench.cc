// What a composite model (lib/model/composite_embedder.h) costs beside its finest member
// alone, same run: a query scan at the shipped query search (2 headings × 3 lateral
// views, T = 48), the views rendered from the as-driven image as the embedding service
// does, for a lite 128 px of 1 m and the composite of it with a lite 128 px of 2 m
// (256 px of 1 m in), and each member alone at its own 128 px. The polar-to-Cartesian
// conversion of the larger image is measured by bench/radar/radar_p2c_bench.
//
//   composite_bench [--threads N] [--reps R] [--scans S]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "lib/common/arg_parser.h"
#include "lib/model/composite_embedder.h"
#include "lib/model/embedder.h"
#include "lib/model/model_folder.h"
#include "lib/model/networks.h"
#include "lib/radar/query_views.h"

namespace {

using namespace radarplace::model;

std::string SaveLite(const std::string& dir, double metres_per_pixel) {
  NetworkConfig c;
  c.head = "projection";
  c.metres_per_pixel = metres_per_pixel;
  EmbeddingNet net(c);
  std::filesystem::remove_all(dir);
  ModelManifest m;
  m.info.query_headings = 2;
  m.info.query_lateral_m = 3.5;
  if (!SaveModelFolder(dir, *net, m).ok()) std::abort();
  return dir;
}

// Seconds for `scans` query scans: render the views, embed them all in one call.
double TimeQueries(Embedder& e, int scans) {
  const ModelInfo& info = e.info();
  const int w = info.width;
  const size_t pixels = static_cast<size_t>(w) * w;
  std::vector<float> scan(pixels);
  for (size_t i = 0; i < pixels; ++i) scan[i] = static_cast<float>((i * 2654435761u) % 1000) / 1000.f;
  const auto views = radarplace::radar::QueryViews({info.query_headings, info.query_lateral_m},
                                                   info.metres_per_pixel);
  std::vector<float> images(views.size() * pixels * scans);
  const auto t0 = std::chrono::steady_clock::now();
  for (int k = 0; k < scans; ++k) {
    radarplace::radar::RenderQueryViews(scan.data(), w, views, images.data() + k * views.size() * pixels);
  }
  auto families = e.Embed(images.data(), static_cast<int>(views.size()) * scans, {});
  if (!families.ok()) std::abort();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

int main(int argc, char** argv) {
  radarplace::ArgParser parser("composite_bench",
                               "A composite model's query cost beside its finest member's, same run.");
  parser.Option("threads", "N", "libtorch intra-op threads", "2")
      .Option("reps", "N", "timed repetitions per side", "7")
      .Option("scans", "N", "query scans per call", "4");
  if (auto exit_code = parser.ParseOrExitCode(std::vector<std::string>(argv + 1, argv + argc))) {
    return *exit_code;
  }
  const auto threads = parser.GetInt("threads"), reps = parser.GetInt("reps"),
             scans = parser.GetInt("scans");
  for (const auto* v : {&threads, &reps, &scans}) {
    if (!v->ok() || **v < 1) {
      std::fprintf(stderr, "composite_bench: --threads, --reps and --scans take integers >= 1\n");
      return 2;
    }
  }
  const std::string fine = SaveLite("/tmp/radarplace_composite_bench_fine", 1.0);
  const std::string wide = SaveLite("/tmp/radarplace_composite_bench_wide", 2.0);
  const std::string both = "/tmp/radarplace_composite_bench_both";
  std::filesystem::remove_all(both);
  if (!WriteCompositeModel({fine, wide}, both).ok()) std::abort();
  const RuntimeOptions rt{.threads = static_cast<int>(*threads)};
  auto single = LoadEmbedder(fine, rt);
  auto second = LoadEmbedder(wide, rt);
  auto composite = LoadEmbedder(both, rt);
  if (!single.ok() || !second.ok() || !composite.ok()) std::abort();
  const int n = static_cast<int>(*scans);
  std::vector<double> a, w, b;
  for (int r = 0; r <= *reps; ++r) {  // round 0 warms up; alternating rounds share the load
    const double ta = TimeQueries(**single, n), tw = TimeQueries(**second, n),
                 tb = TimeQueries(**composite, n);
    if (r > 0) {
      a.push_back(ta);
      w.push_back(tw);
      b.push_back(tb);
    }
  }
  auto median = [](std::vector<double>& v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
  };
  const double ma = median(a), mw = median(w), mb = median(b);
  std::printf("query scans, 6 views each, T=%d, %d scans per call, %ld threads, median of %ld\n",
              ModelInfo{}.default_samples, n, *threads, *reps);
  std::printf("  lite 128 px of 1 m alone (d 256)          %8.2f ms/scan\n", ma * 1e3 / n);
  std::printf("  lite 128 px of 2 m alone (d 256)          %8.2f ms/scan  %.2fx\n", mw * 1e3 / n,
              mw / ma);
  std::printf("  composite of the two (256 px in, d 512)   %8.2f ms/scan  %.2fx  (%.2fx the two alone)\n",
              mb * 1e3 / n, mb / ma, mb / (ma + mw));
  for (const auto& d : {fine, wide, both}) std::filesystem::remove_all(d);
  return 0;
}
