// How a route index finds its candidates: the FAISS structure over the places'
// unit-length search vectors, chosen per route.
//
//   flat  exact inner product over every place (cost grows with the route);
//   hnsw  a Hierarchical Navigable Small World graph (FAISS IndexHNSWFlat): sub-linear,
//         approximate, incremental adds; ≈ 2·M·4 bytes of links per place beside the vector;
//   ivf   an inverted file of k-means cells with 8-bit scalar-quantised codes (FAISS
//         IndexIVFScalarQuantizer): visits `nprobe` of `nlist` cells; trained on the places
//         present when it is built, d bytes + an id per place beside the vector.
//
// Each structure owns the unit vectors (the RouteIndex re-scores its candidates exactly
// from them), so an approximate structure only decides which places get re-scored.
// Search vectors are unit length, so L2 order equals inner-product order; hnsw and ivf
// use L2. The built structure is persisted with the route (Serialize), so a restarted
// server answers from the very same graph or cells.
//
// Thread-safety: Search may run concurrently with itself; Add and Build must not.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"

namespace radarplace::place {

enum class SearchKind : uint8_t { kFlat = 0, kHnsw = 1, kIvf = 2 };

std::string_view SearchKindName(SearchKind kind);
// "flat", "hnsw" or "ivf"; INVALID_ARGUMENT naming the value otherwise.
absl::StatusOr<SearchKind> ParseSearchKind(std::string_view name);

struct SearchStructureOptions {
  SearchKind kind = SearchKind::kFlat;
  int hnsw_m = 32;                // links per node (level 0 has 2·M)
  int hnsw_ef_construction = 64;  // candidate list while inserting
  int hnsw_ef_search = 128;       // candidate list while searching (≥ the candidates asked)
  int ivf_nlist = 0;              // cells; 0 = about 4·√n of the places at build
  int ivf_nprobe = 24;            // cells visited per search
};

// The largest candidate lists and cell counts a structure accepts: FAISS allocates a
// search's heap by efSearch, so a route image (or flag) asking for 400 million would take
// gigabytes per query. Far above any useful setting (the defaults are 64 and 128).
inline constexpr int kMaxHnswEf = 1 << 16;
inline constexpr int kMaxIvfCells = 1 << 20;

// INVALID_ARGUMENT naming the first parameter of `options.kind` outside its range: for
// hnsw, M in [2, 1024] and both candidate lists in [1, kMaxHnswEf]; for ivf, nlist in
// [0, kMaxIvfCells] (0: chosen at build) and nprobe in [1, kMaxIvfCells]. A flat
// structure uses none (images of flat routes have stored zeros).
absl::Status CheckSearchOptions(const SearchStructureOptions& options);

class SearchStructure {
 public:
  // An empty structure for `dim`-float vectors. ivf trains at its first Add, on the
  // vectors of that call (a route's first upload); later adds go to the trained cells.
  static std::unique_ptr<SearchStructure> Create(int dim, const SearchStructureOptions& options);
  // A structure rebuilt from its Serialize() bytes and the `n` unit vectors (n×dim)
  // the route image stores. DATA_LOSS when the bytes are not such a structure or hold
  // other vectors.
  static absl::StatusOr<std::unique_ptr<SearchStructure>> Deserialize(
      int dim, int64_t n, const float* units, const SearchStructureOptions& options,
      std::string_view bytes);
  virtual ~SearchStructure() = default;

  const SearchStructureOptions& options() const { return options_; }
  int dim() const { return dim_; }
  virtual int64_t size() const = 0;

  // Appends `n` unit vectors; their ids continue from size().
  virtual void Add(int64_t n, const float* units) = 0;
  // The unit vector of place `id` (< size()).
  virtual const float* Vector(int64_t id) const = 0;
  // Up to `k` place ids, nearest first by the structure's own (possibly approximate)
  // order. Runs FAISS on the calling thread's OpenMP setting.
  virtual void Search(const float* unit, int64_t k, std::vector<int64_t>* ids) const = 0;
  // The structure's own bytes beyond the vectors the route image already stores
  // (empty for flat, whose vectors the route image holds).
  virtual std::string Serialize() const = 0;
  // Resident bytes of the structure, vectors included.
  virtual size_t MemoryBytes() const = 0;

 protected:
  SearchStructure(int dim, const SearchStructureOptions& options)
      : dim_(dim), options_(options) {}
  int dim_;
  SearchStructureOptions options_;
};

}  // namespace radarplace::place
