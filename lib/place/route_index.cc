#include "lib/place/route_index.h"

#include <omp.h>

#include <algorithm>
#include <mutex>
#include <shared_mutex>

#include "absl/strings/str_cat.h"
#include "lib/place/family_bounds.h"
#include "lib/place/route_index_impl.h"

namespace radarplace::place {

RouteIndex::RouteIndex(int dim, RouteIndexOptions options) {
  options.projection.reset();
  impl_ = std::make_unique<Impl>(std::max(1, dim), std::move(options));
}

absl::StatusOr<RouteIndex> RouteIndex::Create(int dim, RouteIndexOptions options) {
  if (options.projection) {
    const FamilyProjection& p = *options.projection;
    if (p.model_id() != options.model_id) {
      return absl::FailedPreconditionError(absl::StrCat("projection: fit for model \"", p.model_id(),
                                                        "\", not for model \"", options.model_id,
                                                        "\""));
    }
    if (p.in_dim() != dim) {
      return absl::FailedPreconditionError(absl::StrCat("projection: maps ", p.in_dim(),
                                                        "-dim families, the route has ", dim));
    }
  }
  RouteIndex index(1);
  index.impl_ = std::make_unique<Impl>(std::max(1, dim), std::move(options));
  return index;
}

RouteIndex::~RouteIndex() = default;
RouteIndex::RouteIndex(RouteIndex&&) noexcept = default;
RouteIndex& RouteIndex::operator=(RouteIndex&&) noexcept = default;

int RouteIndex::dim() const { return impl_->dim; }
int RouteIndex::stored_dim() const { return impl_->stored_dim; }
bool RouteIndex::compact() const { return impl_->compact(); }
const RouteIndexOptions& RouteIndex::options() const { return impl_->options; }
size_t RouteIndex::size() const {
  std::shared_lock lock(impl_->mutex);
  return impl_->norms.size();
}

SearchStructureOptions RouteIndex::search_options() const {
  std::shared_lock lock(impl_->mutex);
  return impl_->search->options();
}

size_t RouteIndex::MemoryBytes() const {
  std::shared_lock lock(impl_->mutex);
  const Impl& m = *impl_;
  size_t bytes = m.search->MemoryBytes() + m.norms.size() * sizeof(float) +
                 m.variances.size() * sizeof(float) + m.variance_codes.size() +
                 m.log_variance_sums.size() * sizeof(double) +
                 m.timestamps.size() * sizeof(int64_t) + m.poses.size() * sizeof(radar::Pose2D);
  for (const auto* strings : {&m.runs, &m.scan_contexts}) {
    for (const std::string& r : *strings) {
      bytes += sizeof(std::string) + (r.size() > 15 ? r.capacity() : 0);
    }
  }
  return bytes;
}

void RouteIndex::Rebuild(const SearchStructureOptions& search) {
  std::unique_lock lock(impl_->mutex);
  const std::vector<float> units = impl_->AllUnits();
  auto next = SearchStructure::Create(impl_->stored_dim, search);
  next->Add(static_cast<int64_t>(impl_->norms.size()), units.data());
  impl_->search = std::move(next);
}

absl::Status RouteIndex::Add(Place place) {
  std::vector<Place> one;
  one.push_back(std::move(place));
  return AddBatch(std::move(one));
}

absl::Status RouteIndex::AddBatch(std::vector<Place> places) {
  std::unique_lock lock(impl_->mutex);
  for (size_t i = 0; i < places.size(); ++i) {
    if (auto s = impl_->Validate(places[i], impl_->norms.size() + i); !s.ok()) return s;
  }
  impl_->AppendPlaces(places);
  return absl::OkStatus();
}

absl::StatusOr<std::vector<Candidate>> RouteIndex::Search(const float* mean,
                                                          const float* variance,
                                                          const SearchOptions& options) const {
  const int d = impl_->dim;
  if (mean == nullptr) return absl::InvalidArgumentError("route search: mean is null");
  if (options.rerank == Rerank::kKl && variance == nullptr) {
    return absl::InvalidArgumentError("route search: KL re-ranking needs the query variance");
  }
  if (options.top_k < 1 || options.num_candidates < 1) {
    return absl::InvalidArgumentError(absl::StrCat("route search: top_k and num_candidates must be ",
                                                   "≥ 1, got ", options.top_k, " and ",
                                                   options.num_candidates));
  }
  if (auto s = CheckFamily(mean, variance, d, "route search: query "); !s.ok()) return s;
  const StoredQuery q = impl_->ToStored(mean, variance);

  std::shared_lock lock(impl_->mutex);
  const int64_t n = static_cast<int64_t>(impl_->norms.size());
  std::vector<Candidate> result;
  if (n == 0) return result;
  const int64_t k = std::min<int64_t>(std::max(options.num_candidates, options.top_k), n);
  std::vector<int64_t> ids;
  omp_set_num_threads(std::max(1, options.faiss_threads));  // this thread's OpenMP only
  impl_->search->Search(q.unit.data(), k, &ids);

  std::vector<float> raw(impl_->stored_dim);
  result.reserve(ids.size());
  for (int64_t id : ids) {
    Candidate cand;
    cand.place_id = id;
    cand.cosine_distance = impl_->CosineDistance(q, id);
    if (variance != nullptr) cand.kl = impl_->Kl(q, id, raw.data());
    cand.timestamp_us = impl_->timestamps[id];
    cand.pose = impl_->poses[id];
    cand.run = impl_->runs[id];
    result.push_back(std::move(cand));
  }
  const bool by_kl = options.rerank == Rerank::kKl;
  std::sort(result.begin(), result.end(), [by_kl](const Candidate& a, const Candidate& b) {
    const float da = by_kl ? a.kl : a.cosine_distance;
    const float db = by_kl ? b.kl : b.cosine_distance;
    if (da != db) return da < db;
    return a.place_id < b.place_id;
  });
  if (static_cast<int64_t>(result.size()) > options.top_k) result.resize(options.top_k);
  return result;
}

absl::Status RouteIndex::Distances(const float* mean, const float* variance,
                                   const std::vector<int64_t>& ids, Rerank rerank,
                                   std::vector<float>* out) const {
  if (rerank == Rerank::kKl && variance == nullptr) {
    return absl::InvalidArgumentError("route distances: KL needs the query variance");
  }
  if (auto s = CheckFamily(mean, variance, impl_->dim, "route distances: query "); !s.ok()) return s;
  const StoredQuery q = impl_->ToStored(mean, rerank == Rerank::kKl ? variance : nullptr);
  std::shared_lock lock(impl_->mutex);
  return impl_->DistancesLocked(q, ids, rerank, out);
}

absl::Status RouteIndex::PlaceDistances(int64_t anchor, const std::vector<int64_t>& ids,
                                        Rerank rerank, std::vector<float>* out) const {
  std::shared_lock lock(impl_->mutex);
  if (auto s = impl_->CheckId(anchor); !s.ok()) return s;
  return impl_->DistancesLocked(impl_->PlaceAsQuery(anchor), ids, rerank, out);
}

absl::StatusOr<Place> RouteIndex::GetPlace(int64_t id) const {
  std::shared_lock lock(impl_->mutex);
  if (auto s = impl_->CheckId(id); !s.ok()) return s;
  const StoredQuery q = impl_->PlaceAsQuery(id);
  Place p;
  p.mean = q.mean;
  p.variance = q.variance;
  p.timestamp_us = impl_->timestamps[id];
  p.pose = impl_->poses[id];
  p.run = impl_->runs[id];
  p.scan_context = impl_->scan_contexts[id];
  return p;
}

absl::StatusOr<PlaceInfo> RouteIndex::GetPlaceInfo(int64_t id) const {
  std::shared_lock lock(impl_->mutex);
  if (auto s = impl_->CheckId(id); !s.ok()) return s;
  return PlaceInfo{impl_->timestamps[id], impl_->poses[id], impl_->runs[id],
                   impl_->scan_contexts[id]};
}

absl::Status RouteIndex::ScanContexts(const std::vector<int64_t>& ids,
                                      std::vector<std::string>* out) const {
  std::shared_lock lock(impl_->mutex);
  out->clear();
  out->reserve(ids.size());
  for (int64_t id : ids) {
    if (auto s = impl_->CheckId(id); !s.ok()) return s;
    out->push_back(impl_->scan_contexts[id]);
  }
  return absl::OkStatus();
}

}  // namespace radarplace::place
