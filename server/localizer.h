// One localization against a route snapshot: validates the query family, searches the
// route (FAISS over means, KL re-rank) and applies the acceptance rule.
//
// Acceptance (docs/services.md): accepted ⇔ there is a best candidate, its
// KL(query ‖ place) ≤ max_kl, and the query's mean variance ≤ max_uncertainty, where
// each limit is the route's (calibrated or uploaded) value, else the server default,
// and 0 means no limit.
//
// Thread-safe (pure functions over immutable snapshots).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "radarplace/v1/embedding.pb.h"
#include "radarplace/v1/map.pb.h"
#include "server/route_store.h"
#include "server/server.h"

namespace radarplace::server {

inline constexpr uint32_t kDefaultTopK = 5;
inline constexpr uint32_t kMaxTopK = 100;

// INVALID_ARGUMENT naming `field` for a family that cannot be searched against a
// route of `dim` (wrong length, NaN/Inf, negative variance, missing variance) or whose
// Scan Context descriptor is malformed (CheckScanContext);
// FAILED_PRECONDITION when model_id differs from `model_id`.
absl::Status ValidateFamily(const v1::Embedding& embedding, const std::string& model_id, int dim,
                            const std::string& field);

// One place found by a search over a query's views (headings, lateral offsets), with
// the view at which it was nearest.
struct ViewCandidate {
  place::Candidate candidate;
  uint32_t quarter_turns = 0;     // clockwise quarter turns of the query
  double lateral_offset_m = 0;    // Embedding.lateral_offset_m of that view
  // Set when the candidate was re-ranked with Scan Context and both descriptors compare.
  std::optional<double> scan_context_distance;
};

// Re-orders `candidates` (in `rank_by` order) as ScanContextRerank says, setting each
// compared candidate's scan_context_distance. Places' descriptors come from `index`
// (Place::scan_context holds a serialized v1::ScanContextDescriptor). INTERNAL for a
// stored descriptor that does not parse.
absl::Status RerankWithScanContext(const place::RouteIndex& index,
                                   const v1::ScanContextDescriptor& query,
                                   const ScanContextRerank& rerank, place::Rerank rank_by,
                                   std::vector<ViewCandidate>* candidates);

// The `rank_by` distance a candidate is ordered by (KL or cosine).
float RankDistance(const place::Candidate& c, place::Rerank rank_by);

// Searches `index` with each family of one scan (as driven first, then its other views)
// and keeps every place once, at its nearest view (ties: the earlier view); sorted by
// search.rerank's distance (ties by place), at most search.top_k.
absl::StatusOr<std::vector<ViewCandidate>> SearchViews(
    const place::RouteIndex& index, const std::vector<v1::Embedding>& views,
    const place::SearchOptions& search);

// Searches `route` with validated families of one scan, the first as driven and any
// others its query views (turned, shifted sideways; each carries its quarter_turns and
// lateral_offset_m). Each place is kept at its nearest view; candidates come in `rank_by` order and the
// first of them is the one acceptance judges; the query uncertainty is the as-driven
// family's. With `scan_context` on and a descriptor on the as-driven family, the
// shortlist is re-ranked with Scan Context first. top_k 0 → kDefaultTopK.
absl::StatusOr<v1::LocalizeResponse> LocalizeFamily(const RouteSnapshot& route,
                                                    const std::vector<v1::Embedding>& views,
                                                    uint32_t top_k,
                                                    int num_candidates,
                                                    const DefaultThresholds& defaults,
                                                    place::Rerank rank_by = place::Rerank::kKl,
                                                    const ScanContextRerank& scan_context = {});

}  // namespace radarplace::server
