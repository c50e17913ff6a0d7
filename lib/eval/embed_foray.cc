#include "lib/eval/embed_foray.h"

#include <algorithm>
#include <atomic>
#include <future>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>

#include "absl/strings/str_cat.h"
#include "lib/common/parallel_for.h"
#include "lib/common/progress.h"
#include "lib/radar/cartesian.h"
#include "lib/radar/cartesian_cache.h"

namespace radarplace::eval {

place::EmbeddingView ForayEmbeddings::View(place::Metric metric) const {
  place::EmbeddingView v;
  v.rows = rows * views;
  v.dim = dim;
  if (place::MetricUsesVariance(metric)) {
    v.mean = mean.data();
    v.variance = variance.empty() ? nullptr : variance.data();
  } else {
    v.mean = deterministic.data();
  }
  return v;
}

radar::QuerySearch ServedQuerySearch(const model::ModelInfo& info) {
  radar::QuerySearch search;
  search.headings = info.query_headings;
  search.lateral_m = info.query_lateral_m;
  return search;
}

absl::StatusOr<ForayEmbeddings> EmbedForay(const radar::Foray& foray, model::Embedder& embedder,
                                           const EmbedForayOptions& options) {
  const model::ModelInfo& info = embedder.info();
  const int w = info.width;
  if (auto s = radar::ValidateQuerySearch(options.search, w, info.metres_per_pixel); !s.ok()) {
    return s;
  }
  const std::vector<radar::QueryView> view_list =
      radar::QueryViews(options.search, info.metres_per_pixel);
  const int views = static_cast<int>(view_list.size());
  const int64_t n = static_cast<int64_t>(foray.size());
  const int bs = std::max(1, options.batch_size);
  radar::CartesianGeometry geometry;
  geometry.width = w;
  geometry.metres_per_pixel = info.metres_per_pixel;
  // Bounded: real forays' encoders start at a slightly different count scan by scan.
  radar::PolarToCartesianCache converters(geometry, /*max_tables=*/64);

  auto prepare = [&](int64_t first, int count) -> absl::StatusOr<std::vector<float>> {
    const size_t pixels = static_cast<size_t>(w) * w;
    std::vector<float> images(static_cast<size_t>(count) * views * pixels);
    absl::Status s = ParallelFor(count, options.threads, [&](int64_t k) -> absl::Status {
      auto scan = foray.ReadScan(first + k);
      if (!scan.ok()) return scan.status();
      float* as_driven = images.data() + k * views * pixels;
      if (auto c = converters.Convert(*scan, as_driven); !c.ok()) return c;
      radar::RenderQueryViews(as_driven, w, view_list, as_driven);
      return absl::OkStatus();
    });
    if (!s.ok()) return s;
    return images;
  };

  ForayEmbeddings out;
  out.rows = n;
  out.views = views;
  std::optional<Progress> progress;  // absent when quiet: Progress prints on destruction
  if (options.show_progress) progress.emplace(options.label, n, "scans");
  model::EmbedOptions eo;
  eo.samples = options.samples;
  eo.deterministic_only = options.deterministic_only;
  eo.closed_form = options.closed_form;
  std::future<absl::StatusOr<std::vector<float>>> pending;
  if (n > 0) pending = std::async(std::launch::async, prepare, 0, static_cast<int>(std::min<int64_t>(bs, n)));
  for (int64_t first = 0; first < n; first += bs) {
    const int count = static_cast<int>(std::min<int64_t>(bs, n - first));
    auto images = pending.get();
    if (!images.ok()) return images.status();
    const int64_t next = first + bs;
    if (next < n) {
      pending = std::async(std::launch::async, prepare, next,
                           static_cast<int>(std::min<int64_t>(bs, n - next)));
    }
    eo.seed = options.seed == 0 ? 0 : options.seed + static_cast<uint64_t>(first / bs);
    auto families = embedder.Embed(images->data(), count * views, eo);
    if (!families.ok()) {
      if (pending.valid()) pending.wait();
      return absl::Status(families.status().code(),
                          absl::StrCat(foray.dir(), ": embedding scans ", first, "..",
                                       first + count - 1, ": ", families.status().message()));
    }
    if (static_cast<int>(families->size()) != count * views) {
      if (pending.valid()) pending.wait();
      return absl::InternalError(absl::StrCat("embedder returned ", families->size(),
                                              " families for ", count * views, " images"));
    }
    for (const model::EmbeddingFamily& f : *families) {
      const int d = static_cast<int>(f.deterministic.empty() ? f.mean.size() : f.deterministic.size());
      if (out.dim == 0) out.dim = d;
      if (d != out.dim || (!f.mean.empty() && static_cast<int>(f.mean.size()) != out.dim) ||
          (!f.variance.empty() && static_cast<int>(f.variance.size()) != out.dim)) {
        if (pending.valid()) pending.wait();
        return absl::InternalError(absl::StrCat("embedder returned inconsistent dims (", d,
                                                " vs ", out.dim, ")"));
      }
      if (!f.variance.empty()) out.samples = f.samples;
      out.deterministic.insert(out.deterministic.end(), f.deterministic.begin(),
                               f.deterministic.end());
      out.mean.insert(out.mean.end(), f.mean.begin(), f.mean.end());
      out.variance.insert(out.variance.end(), f.variance.begin(), f.variance.end());
    }
    if (progress) progress->Update(first + count);
  }
  if (progress) progress->Finish();
  // A model that gave no deterministic output: fall back to the family means.
  if (out.deterministic.empty()) out.deterministic = out.mean;
  return out;
}

absl::StatusOr<std::vector<baseline::ScanContext>> ScanContextForay(
    const radar::Foray& foray, const baseline::ScanContextOptions& options, int threads,
    bool show_progress) {
  const int64_t n = static_cast<int64_t>(foray.size());
  std::vector<baseline::ScanContext> out(n);
  std::atomic<int64_t> done{0};
  std::optional<Progress> progress;
  if (show_progress) progress.emplace("scan context", n, "scans");
  std::mutex progress_mu;
  absl::Status s = ParallelFor(n, threads, [&](int64_t i) -> absl::Status {
    auto scan = foray.ReadScan(i);
    if (!scan.ok()) return scan.status();
    auto sc = baseline::MakeScanContext(*scan, options);
    if (!sc.ok()) {
      return absl::Status(sc.status().code(),
                          absl::StrCat(foray.scan_path(i), ": ", sc.status().message()));
    }
    out[i] = std::move(*sc);
    const int64_t d = ++done;
    if (progress && progress_mu.try_lock()) {
      progress->Update(d);
      progress_mu.unlock();
    }
    return absl::OkStatus();
  });
  if (!s.ok()) return s;
  if (progress) progress->Finish();
  return out;
}

}  // namespace radarplace::eval
