// The map service's index of one route: every taught place with its MC-dropout family.
//
// Search is two-stage: a FAISS search structure over the L2-normalised means
// (search_structure.h: exact flat, or approximate HNSW / IVF for large routes) proposes
// `num_candidates` places, whose cosine distances are then computed exactly and which are
// re-ranked by KL(query ‖ place) using the stored variances (see distances.h for the
// direction). Each result carries both distances so callers can threshold either.
//
// Compact families (RouteIndexOptions::projection): places and queries are mapped by a
// model's FamilyProjection to k ≪ d dimensions, and variances are kept as 8-bit codes
// (variance_codec.h); search and KL then run in that space. At d = 4096 → k = 256 a
// place's family takes 1.3 KiB instead of 32 KiB. GetPlace and the distances then refer
// to the projected family.
//
// Threading: FAISS parallelises a search with OpenMP on the *calling* thread. A server
// answers many single-query searches concurrently from its own threads, so by default
// Search runs FAISS with ONE OpenMP thread per call (SearchOptions::faiss_threads = 1),
// set with omp_set_num_threads on the calling thread only (OpenMP's thread-count setting
// is per thread), and concurrency comes from the callers. Batch evaluation may pass more.
//
// Thread-safety: thread-safe. Search, size(), place() and Serialize/Save may run
// concurrently with each other; Add/AddBatch take an exclusive lock and wait for
// searches in flight (internally a reader–writer lock).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "lib/place/distances.h"
#include "lib/place/family_projection.h"
#include "lib/place/search_structure.h"
#include "lib/radar/ground_truth.h"

namespace radarplace::place {

// One taught place. mean and variance have the index's dim entries.
struct Place {
  std::vector<float> mean;
  std::vector<float> variance;
  int64_t timestamp_us = 0;
  radar::Pose2D pose;     // ground truth or the teach run's odometry; zeros when unknown
  std::string run;        // name of the teach run (foray) the place came from
  // The teach scan's verification descriptor (the map service's Scan Context cells),
  // opaque here, at most kMaxScanContextBytes; empty when the place has none.
  std::string scan_context;
};

inline constexpr size_t kMaxScanContextBytes = 1 << 16;

// One search result.
struct Candidate {
  int64_t place_id = 0;       // index of the place in insertion order
  float kl = 0;               // KL(query ‖ place), variance-floored
  float cosine_distance = 0;  // 1 − cos(query mean, place mean)
  int64_t timestamp_us = 0;   // copied from the place
  radar::Pose2D pose;
  std::string run;
};

enum class Rerank {
  kKl,      // order the FAISS candidates by KL(query ‖ place) (the paper's KL method)
  kCosine,  // keep FAISS's cosine order (no re-ranking)
};

struct SearchOptions {
  int top_k = 1;              // results returned (≤ num_candidates)
  int num_candidates = 25;    // FAISS candidates re-ranked; clamped to size()
  Rerank rerank = Rerank::kKl;
  int faiss_threads = 1;      // OpenMP threads for this call's FAISS search
};

struct RouteIndexOptions {
  float variance_floor = kDefaultVarianceFloor;
  // The structure a new index searches with; an index read from an image keeps the one
  // it was saved with.
  SearchStructureOptions search;
  // Compact families: set (with the route's model id) to store projected families.
  // RouteIndex::Create checks that the projection was fit for this model and dim.
  std::shared_ptr<const FamilyProjection> projection;
  std::string model_id;
};

// A place's descriptive fields without its family.
struct PlaceInfo {
  int64_t timestamp_us = 0;
  radar::Pose2D pose;
  std::string run;
  std::string scan_context;  // Place::scan_context
};

class RouteIndex {
 public:
  // An empty exact-family index for embeddings of `dim` floats (dim ≥ 1); a projection
  // in `options` is ignored (use Create).
  explicit RouteIndex(int dim, RouteIndexOptions options = {});
  // An empty index, compact when options.projection is set. FAILED_PRECONDITION when the
  // projection was fit for another model id or embedding length.
  static absl::StatusOr<RouteIndex> Create(int dim, RouteIndexOptions options);
  ~RouteIndex();
  RouteIndex(RouteIndex&&) noexcept;
  RouteIndex& operator=(RouteIndex&&) noexcept;

  int dim() const;          // the families' length, as added and queried
  int stored_dim() const;   // the length stored and searched (k when compact)
  bool compact() const;
  size_t size() const;
  const RouteIndexOptions& options() const;
  SearchStructureOptions search_options() const;
  // Resident bytes of the places' families, search structure and descriptions.
  size_t MemoryBytes() const;

  // Rebuilds the search structure over the current places with `search` (e.g. when a
  // route outgrows flat search, or its IVF cells were trained on a small first upload).
  void Rebuild(const SearchStructureOptions& search);

  // Appends one place. Errors (nothing added): wrong mean/variance length, a
  // non-finite value, a negative variance, or an all-zero mean.
  absl::Status Add(Place place);
  // Appends all or none: every place is validated before any is added.
  absl::Status AddBatch(std::vector<Place> places);

  // The best `top_k` places for a query family. `variance` may be null when the query
  // has no family (then Rerank::kKl is refused). Results are sorted by the re-rank
  // distance ascending (ties by place_id). An empty index returns an empty list.
  absl::StatusOr<std::vector<Candidate>> Search(const float* mean, const float* variance,
                                                const SearchOptions& options = {}) const;

  // The distances Search reports (KL(query ‖ place) or 1 − cosine) from a query family
  // to the places `ids`, in that order, without a search: what a sequence filter asks
  // for the places near its hypotheses. OUT_OF_RANGE for an id outside the index.
  absl::Status Distances(const float* mean, const float* variance, const std::vector<int64_t>& ids,
                         Rerank rerank, std::vector<float>* out) const;

  // The same distances from stored place `anchor` (as a query) to the places `ids`:
  // what calibrating a route against its own teach run asks, without copying families.
  absl::Status PlaceDistances(int64_t anchor, const std::vector<int64_t>& ids, Rerank rerank,
                              std::vector<float>* out) const;

  // A copy of place `id` (bounds-checked); compact indices return the projected family
  // (stored_dim floats, variances as decoded).
  absl::StatusOr<Place> GetPlace(int64_t id) const;
  // The places' verification descriptors (Place::scan_context, empty where a place has
  // none), in the order of `ids`. OUT_OF_RANGE for an id outside the index.
  absl::Status ScanContexts(const std::vector<int64_t>& ids, std::vector<std::string>* out) const;
  // Place `id`'s timestamp, pose, run and descriptor.
  absl::StatusOr<PlaceInfo> GetPlaceInfo(int64_t id) const;

  // A self-contained binary image of the index (magic, version, dim, projection,
  // places with their descriptors, search structure, FNV-1a checksum). Deserialize rejects truncated,
  // corrupted or foreign data, naming what is wrong; a flat structure is rebuilt from
  // the stored means, HNSW and IVF are read back as saved. Version-1 images (exact
  // families, flat) and version-2 ones (no descriptors) still load. The image's projection and structure override
  // `options`; only the variance floor is taken from it.
  std::string Serialize() const;
  static absl::StatusOr<RouteIndex> Deserialize(std::string_view bytes,
                                                RouteIndexOptions options = {});
  // Serialize()'s bytes written atomically (lib/common/env.h) and read back. Errors
  // name the path.
  absl::Status Save(const std::string& path) const;
  static absl::StatusOr<RouteIndex> Load(const std::string& path,
                                         RouteIndexOptions options = {});

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace radarplace::place
