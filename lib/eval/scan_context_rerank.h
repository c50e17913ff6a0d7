// Re-ranking a method's shortlist with Scan Context: each query's `candidates` nearest map
// scans by the method keep their order only as far as Scan Context's aligned distance
// agrees. A candidate's distance d becomes d · exp(weight · sc), sc ∈ [0, 2] its Scan
// Context distance to the query; every other map scan becomes d · exp(2 · weight), so no
// scan outside the shortlist can overtake one inside it, and distances stay comparable
// across queries (a threshold on them is still one threshold).
//
// Why: the embedding's misses on same-direction roads are mostly look-alike places far
// away; Scan Context, a description of the scan's fine range/azimuth layout, errs
// differently, and a product of the two only reorders places both consider near.
#pragma once

#include <vector>

#include "absl/status/status.h"
#include "lib/baseline/scan_context.h"

namespace radarplace::eval {

struct ScanContextRerankOptions {
  int candidates = 10;  // shortlist per query
  double weight = 8;    // how strongly Scan Context reorders it; 0 = not at all
  int threads = 2;
  // The descriptors compared (Scan Context's defaults: 40 rings × 120 sectors over the
  // whole scan). The served re-ranking describes scans only as far as the model's image
  // reaches, so that scans cropped to that range (ModelInfo.bins_needed_oxford) describe
  // the same as whole ones.
  baseline::ScanContextOptions descriptor;
};

// `distances` is the query × map matrix (row-major, queries.size() × map.size()), rewritten
// in place. Errors: a size mismatch, candidates < 1, weight < 0 or not finite.
absl::Status RerankWithScanContext(const std::vector<baseline::ScanContext>& queries,
                                   const std::vector<baseline::ScanContext>& map,
                                   const ScanContextRerankOptions& options,
                                   std::vector<float>* distances);

}  // namespace radarplace::eval
