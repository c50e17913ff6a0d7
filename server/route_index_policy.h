// How the map service stores and searches each route: exact or compact families, and
// which search structure (flat / HNSW / IVF) the route's size calls for.
//
// Chosen when a version is committed and recorded in the route's index image, so a
// restart serves the same structure; reported in RouteInfo (search_structure,
// stored_dim, memory_bytes). An appending upload keeps the route's family
// representation (a replacing one applies the current policy) and may move the route
// from flat to approximate search once it crosses the threshold.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "absl/status/statusor.h"
#include "lib/place/family_projection.h"
#include "lib/place/route_index.h"
#include "radarplace/v1/map.pb.h"

namespace radarplace::server {

struct RouteIndexPolicy {
  // A fixed structure for every route; unset: flat below `approximate_above` places,
  // `approximate` at or above it.
  std::optional<place::SearchKind> forced;
  int64_t approximate_above = 50000;
  place::SearchStructureOptions approximate{place::SearchKind::kHnsw};
  // Compact families for new routes of this projection's model; a route of another
  // model is then refused (FAILED_PRECONDITION), not silently stored exact.
  std::shared_ptr<const place::FamilyProjection> projection;
};

// An empty index for a new route of `model_id` (compact when the policy says so).
absl::StatusOr<place::RouteIndex> NewRouteIndex(const RouteIndexPolicy& policy,
                                                const std::string& model_id, int dim);

// The structure a route of `num_places` places should search with.
place::SearchStructureOptions ChooseSearch(const RouteIndexPolicy& policy, int64_t num_places);

// Rebuilds `index`'s structure when it is not the one ChooseSearch names, or when its
// IVF cells were trained on far fewer places than it now holds. true when rebuilt.
bool ApplySearchPolicy(const RouteIndexPolicy& policy, place::RouteIndex* index);

// RouteInfo's search_structure, stored_dim and memory_bytes for `index`.
void DescribeIndex(const place::RouteIndex& index, v1::RouteInfo* info);

}  // namespace radarplace::server
