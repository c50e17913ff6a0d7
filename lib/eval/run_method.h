// One evaluation, end to end: describe the map and query forays (model embeddings or
// Scan Context), build the full query×map distance matrix, and score it.
//
// Both forays need ground truth (gps/ins.csv or global_pose.csv). Thread-compatible;
// uses `threads` workers internally.
#pragma once

#include <string>

#include "absl/status/statusor.h"
#include "lib/baseline/scan_context.h"
#include "lib/eval/embed_foray.h"
#include "lib/eval/metrics.h"
#include "lib/eval/report.h"
#include "lib/eval/scan_context_rerank.h"
#include "lib/model/embedder.h"
#include "lib/place/distances.h"
#include "lib/radar/foray.h"

namespace radarplace::eval {

// Checks that both forays have ground truth; the error names the foray.
absl::Status RequireGroundTruth(const radar::Foray& foray);

// Scores precomputed embeddings with a distance metric (KL metrics use the families,
// cosine/L2 the deterministic embeddings).
absl::StatusOr<MethodResult> EvaluateEmbeddings(const radar::Foray& map,
                                                const radar::Foray& query,
                                                const ForayEmbeddings& map_embeddings,
                                                const ForayEmbeddings& query_embeddings,
                                                place::Metric metric, const std::string& name,
                                                const EvalOptions& options,
                                                float variance_floor = place::kDefaultVarianceFloor,
                                                double variance_prior_samples = 0,
                                                bool normalize_variance_scale = false);

// "family variance: median …, 10th/90th percentile …, share below the floor …": the scale
// a variance floor must be judged against. Empty without families.
std::string DescribeVariances(const ForayEmbeddings& e, float variance_floor);

struct NamedMetric {
  place::Metric metric;
  std::string name;  // e.g. "vTR2" (cosine), "KL-vTR2" (kl)
  float variance_floor = place::kDefaultVarianceFloor;  // KL metrics only
  // KL metrics only: pseudo-samples shrinking each family's variances toward its mean
  // variance before the floor (place::ShrinkFamilyVariances); 0 = the raw variances.
  double variance_prior_samples = 0;
  // KL metrics only: bring every family's variances to one overall scale, the map's
  // geometric-mean variance (place::NormalizeFamilyVarianceScale), after the shrinkage.
  bool normalize_variance_scale = false;
};
// Embeds both forays once with `embedder` (families only when a metric needs them) and
// scores every metric on those embeddings. `map_embeddings`, when given, receives the
// map's embeddings (what a sequence filter calibrates from).
absl::StatusOr<std::vector<MethodResult>> EvaluateModel(const radar::Foray& map,
                                                        const radar::Foray& query,
                                                        model::Embedder& embedder,
                                                        const std::vector<NamedMetric>& metrics,
                                                        const EmbedForayOptions& embed_options,
                                                        const EvalOptions& options,
                                                        ForayEmbeddings* map_embeddings = nullptr);

// The Scan Context baseline (ring-key candidates, aligned distance; others +inf).
absl::StatusOr<MethodResult> EvaluateScanContext(const radar::Foray& map,
                                                 const radar::Foray& query,
                                                 const baseline::ScanContextOptions& sc,
                                                 const EvalOptions& options,
                                                 const std::string& name = "SC",
                                                 int threads = 2, bool show_progress = true);

// Re-ranks an evaluated method's matrix with Scan Context (scan_context_rerank.h): both
// forays are described with the baseline's default descriptor, `r`'s distances are
// rewritten, scored again and a note says how. Errors: a scan that cannot be read, or
// bad options (r is then unchanged).
absl::Status RerankWithScanContext(const radar::Foray& map, const radar::Foray& query,
                                   const ScanContextRerankOptions& rerank,
                                   const EvalOptions& options, MethodResult* r,
                                   bool show_progress = true);

}  // namespace radarplace::eval
