#include "bench/eval/distractor_families.h"

#include <algorithm>
#include <cstring>
#include <memory>
#include <optional>

#include "absl/strings/str_cat.h"
#include "lib/common/env.h"
#include "lib/common/parallel_for.h"
#include "lib/common/progress.h"
#include "lib/radar/cartesian_cache.h"
#include "lib/sim/random.h"
#include "lib/sim/scenario.h"

namespace radarplace::bench {
namespace {

constexpr char kMagic[8] = {'R', 'P', 'D', 'I', 'S', 'T', '0', '1'};

struct CacheKey {
  std::string model_id;
  uint64_t first_seed = 0;
  int64_t count = 0;
  int dim = 0;
};

std::string Header(const CacheKey& k) {
  std::string h(kMagic, sizeof(kMagic));
  auto put = [&h](const void* p, size_t n) { h.append(static_cast<const char*>(p), n); };
  const uint32_t id_len = static_cast<uint32_t>(k.model_id.size());
  put(&id_len, sizeof(id_len));
  h += k.model_id;
  put(&k.first_seed, sizeof(k.first_seed));
  put(&k.count, sizeof(k.count));
  put(&k.dim, sizeof(k.dim));
  return h;
}

// The cached families when the file is whole and made for exactly this key.
std::optional<DistractorFamilies> ReadCache(const std::string& path, const CacheKey& key) {
  std::string bytes;
  if (!Env::Default()->ReadFile(path, &bytes).ok()) return std::nullopt;
  const std::string header = Header(key);
  const size_t body = static_cast<size_t>(key.count) * key.dim * sizeof(float);
  if (bytes.size() != header.size() + 2 * body) return std::nullopt;
  if (bytes.compare(0, header.size(), header) != 0) return std::nullopt;
  DistractorFamilies f;
  f.dim = key.dim;
  f.rows = key.count;
  f.mean.resize(static_cast<size_t>(key.count) * key.dim);
  f.variance.resize(f.mean.size());
  std::memcpy(f.mean.data(), bytes.data() + header.size(), body);
  std::memcpy(f.variance.data(), bytes.data() + header.size() + body, body);
  return f;
}

absl::Status WriteCache(const std::string& path, const CacheKey& key, const DistractorFamilies& f) {
  std::string bytes = Header(key);
  bytes.append(reinterpret_cast<const char*>(f.mean.data()), f.mean.size() * sizeof(float));
  bytes.append(reinterpret_cast<const char*>(f.variance.data()), f.variance.size() * sizeof(float));
  return Env::Default()->WriteFile(path, bytes, /*sync=*/false);
}

}  // namespace

absl::StatusOr<DistractorFamilies> MakeDistractorFamilies(model::Embedder& embedder,
                                                          const DistractorOptions& options) {
  const model::ModelInfo& info = embedder.info();
  if (options.count <= 0) return DistractorFamilies{info.dim, 0, {}, {}};
  const CacheKey key{info.model_id, options.first_seed, options.count, info.dim};
  if (!options.cache.empty()) {
    if (auto cached = ReadCache(options.cache, key)) return std::move(*cached);
  }

  auto preset = sim::PresetByName("benchmark");
  if (!preset.ok()) return preset.status();
  const sim::RadarModel radar{sim::RadarConfig{}};
  radar::CartesianGeometry geometry;
  geometry.width = info.width;
  geometry.metres_per_pixel = info.metres_per_pixel;
  radar::PolarToCartesianCache converters(geometry, /*max_tables=*/64);
  const size_t pixels = static_cast<size_t>(info.width) * info.width;
  constexpr int kBatch = 16;

  DistractorFamilies out;
  out.dim = info.dim;
  out.mean.reserve(static_cast<size_t>(options.count) * info.dim);
  out.variance.reserve(out.mean.capacity());
  std::optional<Progress> progress;
  if (options.show_progress) progress.emplace("distractors", options.count, "scans");

  for (uint64_t seed = options.first_seed; out.rows < options.count; ++seed) {
    const sim::City city = sim::MakeCity(*preset, seed);
    const auto plans = sim::PlanForays(city, *preset, seed, radar);
    std::vector<std::pair<int, int>> jobs;  // (plan, scan), every foray of the city
    for (size_t p = 0; p < plans.size(); ++p) {
      for (int k = 0; k < plans[p].num_scans; ++k) jobs.push_back({static_cast<int>(p), k});
    }
    jobs.resize(std::min<size_t>(jobs.size(), static_cast<size_t>(options.count - out.rows)));
    for (size_t first = 0; first < jobs.size(); first += kBatch) {
      const int n = static_cast<int>(std::min<size_t>(kBatch, jobs.size() - first));
      std::vector<float> images(n * pixels);
      absl::Status rendered = ParallelFor(n, options.threads, [&](int64_t i) -> absl::Status {
        thread_local sim::RadarModel::Buffers buffers;
        const sim::ForayPlan& plan = plans[jobs[first + i].first];
        const int k = jobs[first + i].second;
        const radar::PolarScan scan = radar.Render(city, plan.scene, plan.drive,
                                                   plan.SweepStartUs(k, radar),
                                                   sim::DeriveSeed(plan.seed, k), &buffers);
        return converters.Convert(scan, images.data() + i * pixels);
      });
      if (!rendered.ok()) return rendered;
      auto families = embedder.Embed(images.data(), n, model::EmbedOptions{});
      if (!families.ok()) return families.status();
      for (const model::EmbeddingFamily& f : *families) {
        out.mean.insert(out.mean.end(), f.mean.begin(), f.mean.end());
        out.variance.insert(out.variance.end(), f.variance.begin(), f.variance.end());
      }
      out.rows += n;
      if (progress) progress->Update(out.rows, absl::StrCat("city ", seed));
    }
  }
  if (progress) progress->Finish();
  if (!options.cache.empty()) {
    if (auto s = WriteCache(options.cache, key, out); !s.ok()) return s;
  }
  return out;
}

}  // namespace radarplace::bench
