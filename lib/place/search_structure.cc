#include "lib/place/search_structure.h"

#include <faiss/IndexFlat.h>
#include <faiss/IndexHNSW.h>
#include <faiss/IndexIVF.h>
#include <faiss/IndexScalarQuantizer.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "absl/strings/str_cat.h"
#include "lib/place/byte_image.h"

namespace radarplace::place {

std::string_view SearchKindName(SearchKind kind) {
  switch (kind) {
    case SearchKind::kFlat:
      return "flat";
    case SearchKind::kHnsw:
      return "hnsw";
    case SearchKind::kIvf:
      return "ivf";
  }
  return "unknown";
}

absl::StatusOr<SearchKind> ParseSearchKind(std::string_view name) {
  for (SearchKind k : {SearchKind::kFlat, SearchKind::kHnsw, SearchKind::kIvf}) {
    if (name == SearchKindName(k)) return k;
  }
  return absl::InvalidArgumentError(
      absl::StrCat("search structure: expected flat, hnsw or ivf, got \"", absl::string_view(name.data(), name.size()), "\""));
}

namespace {

using idx_t = faiss::Index::idx_t;

void CollectIds(const std::vector<idx_t>& found, std::vector<int64_t>* ids) {
  ids->clear();
  for (idx_t id : found) {
    if (id >= 0) ids->push_back(id);
  }
}

// Exact: the vectors in an IndexFlatIP, searched exhaustively.
class FlatStructure final : public SearchStructure {
 public:
  FlatStructure(int dim, const SearchStructureOptions& o) : SearchStructure(dim, o), index_(dim) {}
  int64_t size() const override { return index_.ntotal; }
  void Add(int64_t n, const float* units) override {
    if (n > 0) index_.add(n, units);
  }
  const float* Vector(int64_t id) const override { return index_.get_xb() + id * dim_; }
  void Search(const float* unit, int64_t k, std::vector<int64_t>* ids) const override {
    k = std::min<int64_t>(k, size());
    std::vector<float> d(k);
    std::vector<idx_t> found(k);
    if (k > 0) index_.search(1, unit, k, d.data(), found.data());
    CollectIds(found, ids);
  }
  std::string Serialize() const override { return {}; }
  size_t MemoryBytes() const override { return size_t(size()) * dim_ * sizeof(float); }

 private:
  faiss::IndexFlatIP index_;
};

class HnswStructure final : public SearchStructure {
 public:
  HnswStructure(int dim, const SearchStructureOptions& o)
      : SearchStructure(dim, o),
        index_(std::make_unique<faiss::IndexHNSWFlat>(dim, std::max(2, o.hnsw_m))) {
    index_->hnsw.efConstruction = std::max(1, o.hnsw_ef_construction);
    index_->hnsw.efSearch = std::max(1, o.hnsw_ef_search);
  }
  // The graph as saved, over `units` (n × dim); DATA_LOSS unless every level, offset
  // and link is one this graph could have (the bytes never reach FAISS's own reader).
  static absl::StatusOr<std::unique_ptr<HnswStructure>> Restore(int dim, int64_t n,
                                                                const float* units,
                                                                const SearchStructureOptions& o,
                                                                std::string_view bytes);
  int64_t size() const override { return index_->ntotal; }
  void Add(int64_t n, const float* units) override {
    if (n > 0) index_->add(n, units);
  }
  const float* Vector(int64_t id) const override {
    return static_cast<const faiss::IndexFlat*>(index_->storage)->get_xb() + id * dim_;
  }
  void Search(const float* unit, int64_t k, std::vector<int64_t>* ids) const override {
    k = std::min<int64_t>(k, size());
    std::vector<float> d(k);
    std::vector<idx_t> found(k, -1);
    faiss::SearchParametersHNSW params;
    params.efSearch = std::max<int>(options_.hnsw_ef_search, static_cast<int>(k));
    if (k > 0) index_->search(1, unit, k, d.data(), found.data(), &params);
    CollectIds(found, ids);
  }
  // entry point, max level, then levels (n), offsets (n + 1), links (offsets[n]).
  std::string Serialize() const override {
    const faiss::HNSW& h = index_->hnsw;
    ByteWriter w;
    w.Put(static_cast<int32_t>(h.entry_point));
    w.Put(static_cast<int32_t>(h.max_level));
    w.Bytes(h.levels.data(), h.levels.size() * sizeof(int));
    for (size_t o : h.offsets) w.Put(static_cast<uint64_t>(o));
    w.Bytes(h.neighbors.data(), h.neighbors.size() * sizeof(faiss::HNSW::storage_idx_t));
    return w.Section();
  }
  size_t MemoryBytes() const override {
    const auto& h = index_->hnsw;
    return size_t(size()) * dim_ * sizeof(float) + h.neighbors.size() * sizeof(int32_t) +
           h.levels.size() * sizeof(int) + h.offsets.size() * sizeof(size_t);
  }

 private:
  std::unique_ptr<faiss::IndexHNSWFlat> index_;
};

// IVF cells hold 8-bit codes; the float vectors for exact re-scoring live beside them.
class IvfStructure final : public SearchStructure {
 public:
  IvfStructure(int dim, const SearchStructureOptions& o) : SearchStructure(dim, o) {}
  IvfStructure(int dim, const SearchStructureOptions& o,
               std::unique_ptr<faiss::IndexIVFScalarQuantizer> index, const float* units, int64_t n)
      : SearchStructure(dim, o), index_(std::move(index)), units_(units, units + n * dim) {}
  int64_t size() const override { return static_cast<int64_t>(units_.size() / dim_); }
  void Add(int64_t n, const float* units) override {
    if (n <= 0) return;
    if (index_ == nullptr) Train(n, units);
    index_->add(n, units);  // ids continue from ntotal, which equals size()
    units_.insert(units_.end(), units, units + n * dim_);
  }
  const float* Vector(int64_t id) const override { return units_.data() + id * dim_; }
  void Search(const float* unit, int64_t k, std::vector<int64_t>* ids) const override {
    k = std::min<int64_t>(k, size());
    std::vector<float> d(k);
    std::vector<idx_t> found(k, -1);
    faiss::SearchParametersIVF params;
    params.nprobe = static_cast<size_t>(std::max(1, options_.ivf_nprobe));
    if (k > 0 && index_ != nullptr) index_->search(1, unit, k, d.data(), found.data(), &params);
    CollectIds(found, ids);
  }
  // nlist, the cell centroids, the quantiser's trained ranges, each place's cell. The
  // codes are recomputed at load (encoding is deterministic), so nothing FAISS-internal
  // is stored.
  std::string Serialize() const override {
    if (index_ == nullptr) return {};
    ByteWriter w;
    const uint32_t nlist = static_cast<uint32_t>(index_->nlist);
    w.Put(nlist);
    const auto* quantizer = static_cast<const faiss::IndexFlat*>(index_->quantizer);
    w.Bytes(quantizer->get_xb(), size_t(nlist) * dim_ * sizeof(float));
    w.Put(static_cast<uint32_t>(index_->sq.trained.size()));
    w.Floats(index_->sq.trained);
    std::vector<int32_t> cell(size(), -1);
    for (size_t l = 0; l < index_->nlist; ++l) {
      const size_t count = index_->invlists->list_size(l);
      const idx_t* ids = index_->invlists->get_ids(l);
      for (size_t j = 0; j < count; ++j) cell[ids[j]] = static_cast<int32_t>(l);
      index_->invlists->release_ids(l, ids);
    }
    w.Bytes(cell.data(), cell.size() * sizeof(int32_t));
    return w.Section();
  }
  static absl::StatusOr<std::unique_ptr<IvfStructure>> Restore(int dim, int64_t n,
                                                               const float* units,
                                                               const SearchStructureOptions& o,
                                                               std::string_view bytes);
  size_t MemoryBytes() const override {
    size_t bytes = units_.size() * sizeof(float);
    if (index_) bytes += size_t(index_->ntotal) * (index_->code_size + sizeof(idx_t)) +
                         index_->nlist * dim_ * sizeof(float);
    return bytes;
  }

 private:
  void Train(int64_t n, const float* units) {
    // About 4·√n cells, and at least 39 training points per cell (FAISS's k-means floor).
    int64_t nlist = options_.ivf_nlist > 0
                        ? options_.ivf_nlist
                        : static_cast<int64_t>(std::lround(4 * std::sqrt(double(n))));
    nlist = std::clamp<int64_t>(nlist, 1, std::max<int64_t>(1, n / 39));
    options_.ivf_nlist = static_cast<int>(nlist);
    auto quantizer = new faiss::IndexFlatL2(dim_);
    index_ = std::make_unique<faiss::IndexIVFScalarQuantizer>(
        quantizer, dim_, nlist, faiss::ScalarQuantizer::QT_8bit, faiss::METRIC_L2);
    index_->own_fields = true;
    index_->cp.seed = 1234;  // deterministic cells for a given upload
    index_->train(n, units);
  }
  std::unique_ptr<faiss::IndexIVFScalarQuantizer> index_;
  std::vector<float> units_;
};

}  // namespace

absl::Status CheckSearchOptions(const SearchStructureOptions& o) {
  struct Range {
    const char* name;
    int value, lo, hi;
  };
  std::vector<Range> ranges;
  if (o.kind == SearchKind::kHnsw) {
    ranges = {{"hnsw M", o.hnsw_m, 2, 1024},
              {"hnsw efConstruction", o.hnsw_ef_construction, 1, kMaxHnswEf},
              {"hnsw efSearch", o.hnsw_ef_search, 1, kMaxHnswEf}};
  } else if (o.kind == SearchKind::kIvf) {
    ranges = {{"ivf nlist", o.ivf_nlist, 0, kMaxIvfCells},
              {"ivf nprobe", o.ivf_nprobe, 1, kMaxIvfCells}};
  }
  for (const Range& r : ranges) {
    if (r.value < r.lo || r.value > r.hi) {
      return absl::InvalidArgumentError(absl::StrCat(r.name, ": expected ", r.lo, "..", r.hi,
                                                     ", got ", r.value));
    }
  }
  return absl::OkStatus();
}

namespace {

absl::StatusOr<std::unique_ptr<HnswStructure>> HnswStructure::Restore(
    int dim, int64_t n, const float* units, const SearchStructureOptions& o,
    std::string_view bytes) {
  auto bad = [](const std::string& what) {
    return absl::DataLossError(absl::StrCat("search structure: HNSW graph: ", what));
  };
  // M and the candidate lists were checked with the image's parameters (CheckSearchOptions).
  auto s = std::make_unique<HnswStructure>(dim, o);
  faiss::HNSW& h = s->index_->hnsw;
  const size_t header = 8 + size_t(n) * sizeof(int) + size_t(n + 1) * 8;
  ByteReader r = ByteReader::Section(bytes, "search structure: HNSW graph");
  int32_t entry = 0, max_level = 0;
  h.levels.resize(n);
  std::vector<uint64_t> offsets(n + 1);
  if (!r.Get(&entry, "entry point").ok() || !r.Get(&max_level, "max level").ok() ||
      !r.GetBytes(h.levels.data(), size_t(n) * sizeof(int), "levels").ok() ||
      !r.GetBytes(offsets.data(), offsets.size() * 8, "offsets").ok()) {
    return bad(absl::StrCat(bytes.size(), " bytes for ", n, " nodes"));
  }
  // Levels within what M's level probabilities allow; offsets as those levels imply.
  const int top = static_cast<int>(h.cum_nneighbor_per_level.size()) - 1;
  int highest = 0;
  if (offsets[0] != 0) return bad("offsets[0] != 0");
  for (int64_t i = 0; i < n; ++i) {
    if (h.levels[i] < 1 || h.levels[i] > top) {
      return bad(absl::StrCat("node ", i, " has ", h.levels[i], " levels (1..", top, ")"));
    }
    highest = std::max(highest, h.levels[i]);
    if (offsets[i + 1] != offsets[i] + uint64_t(h.cum_nb_neighbors(h.levels[i]))) {
      return bad(absl::StrCat("offsets[", i + 1, "] does not follow from node ", i, "'s levels"));
    }
  }
  const uint64_t links = offsets[n];
  if (r.remaining() != links * sizeof(faiss::HNSW::storage_idx_t)) {
    return bad(absl::StrCat(bytes.size(), " bytes, expected ", header + links * 4));
  }
  if (n > 0 && (entry < 0 || entry >= n || max_level != highest - 1 || h.levels[entry] != highest)) {
    return bad(absl::StrCat("entry point ", entry, " at level ", max_level));
  }
  h.neighbors.resize(links);
  if (!r.GetBytes(h.neighbors.data(), links * 4, "links").ok()) return bad("truncated links");
  for (uint64_t j = 0; j < links; ++j) {
    if (h.neighbors[j] < -1 || h.neighbors[j] >= n) {
      return bad(absl::StrCat("link ", j, " names node ", h.neighbors[j], " of ", n));
    }
  }
  h.offsets.assign(offsets.begin(), offsets.end());
  h.entry_point = n > 0 ? entry : -1;
  h.max_level = n > 0 ? max_level : -1;
  s->index_->storage->add(n, units);
  s->index_->ntotal = n;
  return s;
}

absl::StatusOr<std::unique_ptr<IvfStructure>> IvfStructure::Restore(
    int dim, int64_t n, const float* units, const SearchStructureOptions& o,
    std::string_view bytes) {
  auto bad = [](const std::string& what) {
    return absl::DataLossError(absl::StrCat("search structure: IVF cells: ", what));
  };
  ByteReader r = ByteReader::Section(bytes, "search structure: IVF cells");
  uint32_t nlist = 0, trained = 0;
  if (!r.Get(&nlist, "nlist").ok() || nlist == 0 || nlist > std::max<int64_t>(1, n)) {
    return bad(absl::StrCat("nlist ", nlist, " for ", n, " places"));
  }
  std::vector<float> centroids;
  if (!r.Floats(&centroids, size_t(nlist) * dim, "centroids").ok()) return bad("truncated centroids");
  if (!r.Get(&trained, "trained").ok() || trained != 2u * dim) {
    return bad(absl::StrCat("trained ranges ", trained));
  }
  std::vector<float> ranges;
  if (!r.Floats(&ranges, trained, "ranges").ok()) return bad("truncated ranges");
  std::vector<int32_t> cell(n);
  if (!r.GetBytes(cell.data(), size_t(n) * sizeof(int32_t), "cells").ok() || !r.ExpectEnd().ok()) {
    return bad("cell list does not match the places");
  }
  for (float v : centroids) {
    if (!std::isfinite(v)) return bad("non-finite centroid");
  }
  for (float v : ranges) {
    if (!std::isfinite(v)) return bad("non-finite range");
  }
  std::vector<idx_t> assign(n);
  for (int64_t i = 0; i < n; ++i) {
    if (cell[i] < 0 || uint32_t(cell[i]) >= nlist) {
      return bad(absl::StrCat("place ", i, " in cell ", cell[i], " of ", nlist));
    }
    assign[i] = cell[i];
  }
  auto quantizer = new faiss::IndexFlatL2(dim);
  quantizer->add(nlist, centroids.data());
  auto index = std::make_unique<faiss::IndexIVFScalarQuantizer>(
      quantizer, dim, nlist, faiss::ScalarQuantizer::QT_8bit, faiss::METRIC_L2);
  index->own_fields = true;
  index->sq.trained = std::move(ranges);
  index->is_trained = true;
  if (n > 0) index->add_core(n, units, nullptr, assign.data());
  SearchStructureOptions restored = o;
  restored.ivf_nlist = static_cast<int>(nlist);
  return std::make_unique<IvfStructure>(dim, restored, std::move(index), units, n);
}

}  // namespace

std::unique_ptr<SearchStructure> SearchStructure::Create(int dim,
                                                         const SearchStructureOptions& options) {
  switch (options.kind) {
    case SearchKind::kHnsw:
      return std::make_unique<HnswStructure>(dim, options);
    case SearchKind::kIvf:
      return std::make_unique<IvfStructure>(dim, options);
    case SearchKind::kFlat:
      break;
  }
  return std::make_unique<FlatStructure>(dim, options);
}

absl::StatusOr<std::unique_ptr<SearchStructure>> SearchStructure::Deserialize(
    int dim, int64_t n, const float* units, const SearchStructureOptions& options,
    std::string_view bytes) {
  if (options.kind == SearchKind::kFlat || (options.kind == SearchKind::kIvf && n == 0)) {
    auto s = Create(dim, options);
    s->Add(n, units);
    return s;
  }
  if (options.kind == SearchKind::kHnsw) {
    auto s = HnswStructure::Restore(dim, n, units, options, bytes);
    if (!s.ok()) return s.status();
    return std::unique_ptr<SearchStructure>(std::move(*s));
  }
  auto s = IvfStructure::Restore(dim, n, units, options, bytes);
  if (!s.ok()) return s.status();
  return std::unique_ptr<SearchStructure>(std::move(*s));
}

}  // namespace radarplace::place
