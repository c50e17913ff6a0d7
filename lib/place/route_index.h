// The map service's index of one route: every taught place with its MC-dropout family.
//
// Search is two-stage: FAISS (exact inner product over the
// L2-normalised means, i.e. cosine) proposes `num_candidates` places, then those are
// re-ranked by KL(query ‖ place) using the stored variances (see distances.h for the
// direction). Each result carries both distances so callers can threshold either.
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
#include "lib/radar/ground_truth.h"

namespace radarplace::place {

// One taught place. mean and variance have the index's dim entries.
struct Place {
  std::vector<float> mean;
  std::vector<float> variance;
  int64_t timestamp_us = 0;
  radar::Pose2D pose;     // ground truth or the teach run's odometry; zeros when unknown
  std::string run;        // name of the teach run (foray) the place came from
};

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
};

class RouteIndex {
 public:
  // An empty index for embeddings of `dim` floats (dim ≥ 1).
  explicit RouteIndex(int dim, RouteIndexOptions options = {});
  ~RouteIndex();
  RouteIndex(RouteIndex&&) noexcept;
  RouteIndex& operator=(RouteIndex&&) noexcept;

  int dim() const;
  size_t size() const;
  const RouteIndexOptions& options() const;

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

  // A copy of place `id` (bounds-checked).
  absl::StatusOr<Place> GetPlace(int64_t id) const;

  // A self-contained binary image of the index (magic, version, dim, places, FNV-1a
  // checksum). Deserialize rejects truncated, corrupted or foreign data, naming what
  // is wrong; the FAISS index is rebuilt from the stored means.
  std::string Serialize() const;
  static absl::StatusOr<RouteIndex> Deserialize(std::string_view bytes,
                                                RouteIndexOptions options = {});
  // Plain file write/read of Serialize()'s bytes (no atomic rename or fsync: the
  // caller's route store adds those). Errors name the path.
  absl::Status Save(const std::string& path) const;
  static absl::StatusOr<RouteIndex> Load(const std::string& path,
                                         RouteIndexOptions options = {});

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace radarplace::place
