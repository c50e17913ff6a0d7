#include "lib/place/search_structure.h"

#include <faiss/IndexFlat.h>
#include <faiss/IndexHNSW.h>
#include <faiss/IndexIVF.h>
#include <faiss/IndexScalarQuantizer.h>
#include <faiss/impl/FaissException.h>
#include <faiss/impl/io.h>
#include <faiss/index_io.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "absl/strings/str_cat.h"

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

std::string WriteFaiss(const faiss::Index& index) {
  faiss::VectorIOWriter w;
  faiss::write_index(&index, &w);
  return std::string(w.data.begin(), w.data.end());
}

// FAISS's reader throws on malformed input; the route image's checksum has already
// vouched for these bytes, so a throw here means a writer/reader mismatch.
absl::StatusOr<std::unique_ptr<faiss::Index>> ReadFaiss(std::string_view bytes) {
  faiss::VectorIOReader r;
  r.data.assign(bytes.begin(), bytes.end());
  try {
    return std::unique_ptr<faiss::Index>(faiss::read_index(&r));
  } catch (const std::exception& e) {
    return absl::DataLossError(absl::StrCat("search structure: unreadable FAISS index: ", e.what()));
  }
}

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
  HnswStructure(int dim, const SearchStructureOptions& o, std::unique_ptr<faiss::IndexHNSWFlat> index)
      : SearchStructure(dim, o), index_(std::move(index)) {}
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
  std::string Serialize() const override { return WriteFaiss(*index_); }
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
  std::string Serialize() const override { return index_ ? WriteFaiss(*index_) : std::string(); }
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
  auto read = ReadFaiss(bytes);
  if (!read.ok()) return read.status();
  std::unique_ptr<faiss::Index> index = std::move(*read);
  if (index->d != dim || index->ntotal != n) {
    return absl::DataLossError(absl::StrCat("search structure: FAISS index holds ", index->ntotal,
                                            " vectors of ", index->d, ", the route ", n, " of ",
                                            dim));
  }
  if (options.kind == SearchKind::kHnsw) {
    auto* hnsw = dynamic_cast<faiss::IndexHNSWFlat*>(index.get());
    if (hnsw == nullptr) return absl::DataLossError("search structure: expected an HNSW index");
    index.release();
    auto s = std::make_unique<HnswStructure>(dim, options, std::unique_ptr<faiss::IndexHNSWFlat>(hnsw));
    if (n > 0 && std::memcmp(s->Vector(0), units, size_t(n) * dim * sizeof(float)) != 0) {
      return absl::DataLossError("search structure: HNSW vectors differ from the route's places");
    }
    return std::unique_ptr<SearchStructure>(std::move(s));
  }
  auto* ivf = dynamic_cast<faiss::IndexIVFScalarQuantizer*>(index.get());
  if (ivf == nullptr) return absl::DataLossError("search structure: expected an IVF index");
  index.release();
  SearchStructureOptions o = options;
  o.ivf_nlist = static_cast<int>(ivf->nlist);
  return std::unique_ptr<SearchStructure>(std::make_unique<IvfStructure>(
      dim, o, std::unique_ptr<faiss::IndexIVFScalarQuantizer>(ivf), units, n));
}

}  // namespace radarplace::place
