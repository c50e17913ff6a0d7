#include "server/route_index_policy.h"

#include <cmath>

#include "absl/strings/str_cat.h"

namespace radarplace::server {

absl::StatusOr<place::RouteIndex> NewRouteIndex(const RouteIndexPolicy& policy,
                                                const std::string& model_id, int dim) {
  place::RouteIndexOptions options;
  options.search = ChooseSearch(policy, 0);
  options.model_id = model_id;
  options.projection = policy.projection;
  auto index = place::RouteIndex::Create(dim, options);
  if (!index.ok()) {
    return absl::FailedPreconditionError(absl::StrCat(
        "model_id: this server stores compact families, and its ", index.status().message(),
        "; start it without --compact-families or with this model's projection"));
  }
  return index;
}

place::SearchStructureOptions ChooseSearch(const RouteIndexPolicy& policy, int64_t num_places) {
  place::SearchStructureOptions o = policy.approximate;
  if (policy.forced.has_value()) {
    o.kind = *policy.forced;
  } else if (num_places < policy.approximate_above) {
    o.kind = place::SearchKind::kFlat;
  }
  return o;
}

bool ApplySearchPolicy(const RouteIndexPolicy& policy, place::RouteIndex* index) {
  const int64_t n = static_cast<int64_t>(index->size());
  const place::SearchStructureOptions want = ChooseSearch(policy, n);
  const place::SearchStructureOptions have = index->search_options();
  bool rebuild = want.kind != have.kind;
  if (!rebuild && have.kind == place::SearchKind::kIvf && want.ivf_nlist == 0) {
    // Cells trained on a small first upload: retrain once the route has doubled past them.
    const double ideal = 4 * std::sqrt(double(n));
    rebuild = have.ivf_nlist < ideal / 2 && have.ivf_nlist < n / 39;
  }
  if (rebuild) index->Rebuild(want);
  return rebuild;
}

void DescribeIndex(const place::RouteIndex& index, v1::RouteInfo* info) {
  info->set_search_structure(std::string(place::SearchKindName(index.search_options().kind)));
  info->set_stored_dim(static_cast<uint32_t>(index.stored_dim()));
  info->set_memory_bytes(index.MemoryBytes());
}

}  // namespace radarplace::server
