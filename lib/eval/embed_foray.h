// Turning a whole foray into per-scan descriptors for evaluation: MC-dropout embedding
// families from a model, or Scan Context descriptors for the baseline.
//
// Scans are decoded and converted (radar::PolarToCartesian, the model's W and m/px) on
// worker threads, one batch ahead of the model, so disk and remap overlap the network.
// Thread-safety: each call is independent; the Embedder must be thread-safe (it is).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "lib/baseline/scan_context.h"
#include "lib/model/embedder.h"
#include "lib/place/distances.h"
#include "lib/radar/foray.h"
#include "lib/radar/query_views.h"

namespace radarplace::eval {

// Row-major per-scan embeddings of one foray. `variance` is empty when only
// deterministic embeddings were computed. With V > 1 query views (radar::QueryViews:
// headings, lateral offsets) each scan has V rows, scan i at view v at row i·V + v.
struct ForayEmbeddings {
  int dim = 0;
  int64_t rows = 0;      // scans (the matrices hold rows × views rows)
  int views = 1;
  int samples = 0;  // T of the families (0 when only deterministic embeddings were made)
  std::vector<float> mean;
  std::vector<float> variance;
  std::vector<float> deterministic;
  // The view a distance needs: families (mean, variance) for KL metrics, else the
  // deterministic embeddings.
  place::EmbeddingView View(place::Metric metric) const;
};

struct EmbedForayOptions {
  int samples = 0;               // T; 0 = the model's default
  bool deterministic_only = false;
  bool closed_form = false;      // closed-form families (model::EmbedOptions::closed_form)
  // The views each scan is embedded at (radar::QuerySearch): headings 1 (as driven), 2
  // (and turned 180°) or 4 (every quarter turn), each also seen from one lane to either
  // side when lateral_m > 0. A query tried at several views matches a place revisited at
  // another heading or in another lane with a network invariant to neither. Places are
  // embedded as driven (the default).
  radar::QuerySearch search;
  int batch_size = 16;           // scans per Embed call
  int threads = 2;               // decode/convert workers
  // Dropout masks: 0 = from each scan's content and the model id (what the server does,
  // so offline families equal served ones); N = batch b uses seed N + b.
  uint64_t seed = 0;
  bool show_progress = true;
  std::string label = "embed";   // progress-bar label
};

// The query search a model is served with (ModelInfo::query_headings, query_lateral_m).
radar::QuerySearch ServedQuerySearch(const model::ModelInfo& info);

// Errors: a scan that cannot be read, a model error, or scans of differing shapes that
// the model's input cannot take (errors name the scan file).
absl::StatusOr<ForayEmbeddings> EmbedForay(const radar::Foray& foray, model::Embedder& embedder,
                                           const EmbedForayOptions& options = {});

// Scan Context descriptors of every scan, computed on `threads` workers.
absl::StatusOr<std::vector<baseline::ScanContext>> ScanContextForay(
    const radar::Foray& foray, const baseline::ScanContextOptions& options, int threads = 2,
    bool show_progress = true);

}  // namespace radarplace::eval
