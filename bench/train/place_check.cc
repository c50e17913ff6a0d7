// Does a trained model place a repeat scan near its true place? For every query scan
// (with ground truth) the true place is the map scan nearest in position (counted only
// within 25 m); a random map scan more than 25 m away is the impostor. A query counts as
// correctly ordered when its embedding is nearer the true place's than the impostor's.
// Also prints Recall@1 (nearest map embedding within 25 m) for context.
//
//   place_check MODEL_DIR MAP_FORAY QUERY_FORAY [--seed N] [--threads N]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "lib/model/embedder.h"
#include "lib/radar/foray.h"
#include "lib/train/batch_loader.h"

namespace {

using radarplace::model::EmbeddingFamily;

std::vector<EmbeddingFamily> EmbedForay(radarplace::model::Embedder& embedder,
                                        const radarplace::radar::Foray& foray) {
  const auto& info = embedder.info();
  radarplace::train::ImageRenderer renderer({info.width, info.metres_per_pixel});
  std::vector<EmbeddingFamily> out;
  const size_t pixels = static_cast<size_t>(info.width) * info.width;
  const size_t chunk = 16;  // images per Embed call
  std::vector<float> images(chunk * pixels);
  for (size_t start = 0; start < foray.size(); start += chunk) {
    const size_t count = std::min(chunk, foray.size() - start);
    for (size_t i = 0; i < count; ++i) {
      auto scan = foray.ReadScan(start + i);
      if (!scan.ok() || !renderer.Render(*scan, 0, images.data() + i * pixels).ok()) {
        std::fprintf(stderr, "cannot read %s\n", foray.scan_path(start + i).c_str());
        std::exit(1);
      }
    }
    auto families = embedder.Embed(images.data(), static_cast<int>(count), {.deterministic_only = true});
    if (!families.ok()) std::exit(1);
    for (auto& f : *families) out.push_back(std::move(f));
  }
  return out;
}

double Distance(const std::vector<float>& a, const std::vector<float>& b) {
  double s = 0;
  for (size_t k = 0; k < a.size(); ++k) s += (a[k] - b[k]) * (a[k] - b[k]);
  return std::sqrt(s);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 4) {
    std::fprintf(stderr, "usage: place_check MODEL_DIR MAP_FORAY QUERY_FORAY [--seed N] [--threads N]\n");
    return 2;
  }
  unsigned seed = 1;
  int threads = 2;
  for (int i = 4; i + 1 < argc; i += 2) {
    if (std::string(argv[i]) == "--seed") seed = std::atoi(argv[i + 1]);
    if (std::string(argv[i]) == "--threads") threads = std::atoi(argv[i + 1]);
  }
  auto embedder = radarplace::model::LoadEmbedder(argv[1], {.threads = threads});
  auto map = radarplace::radar::Foray::Open(argv[2]);
  auto query = radarplace::radar::Foray::Open(argv[3]);
  if (!embedder.ok() || !map.ok() || !query.ok() || !map->has_ground_truth() ||
      !query->has_ground_truth()) {
    std::fprintf(stderr, "need a model folder and two forays with ground truth\n");
    return 1;
  }
  const auto map_e = EmbedForay(**embedder, *map);
  const auto query_e = EmbedForay(**embedder, *query);
  std::mt19937 rng(seed);
  int counted = 0, ordered = 0, recall1 = 0;
  for (size_t q = 0; q < query->size(); ++q) {
    const auto& p = query->poses()[q];
    size_t best = 0;
    double best_d = 1e18;
    std::vector<size_t> far;
    for (size_t m = 0; m < map->size(); ++m) {
      const double d = std::hypot(map->poses()[m].x - p.x, map->poses()[m].y - p.y);
      if (d < best_d) best_d = d, best = m;
      if (d > 25.0) far.push_back(m);
    }
    if (best_d > 25.0 || far.empty()) continue;
    ++counted;
    const size_t impostor = far[rng() % far.size()];
    ordered += Distance(query_e[q].deterministic, map_e[best].deterministic) <
               Distance(query_e[q].deterministic, map_e[impostor].deterministic);
    size_t nearest = 0;
    double nearest_e = 1e18;
    for (size_t m = 0; m < map->size(); ++m) {
      const double e = Distance(query_e[q].deterministic, map_e[m].deterministic);
      if (e < nearest_e) nearest_e = e, nearest = m;
    }
    recall1 += std::hypot(map->poses()[nearest].x - p.x, map->poses()[nearest].y - p.y) <= 25.0;
  }
  std::printf("model %s (%s): %d queries with a map scan within 25 m\n",
              (*embedder)->info().model_id.c_str(), (*embedder)->info().strategy.c_str(), counted);
  std::printf("  true place nearer than a random far map scan: %d/%d = %.1f%%\n", ordered, counted,
              counted ? 100.0 * ordered / counted : 0.0);
  std::printf("  Recall@1 (25 m): %d/%d = %.1f%%\n", recall1, counted,
              counted ? 100.0 * recall1 / counted : 0.0);
  return 0;
}
