#include "lib/place/route_index.h"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <mutex>
#include <optional>
#include <shared_mutex>
#include <sstream>

#include "absl/strings/str_cat.h"
#include "lib/place/byte_image.h"
#include "lib/place/family_bounds.h"
#include "lib/place/variance_codec.h"

namespace radarplace::place {

namespace {

constexpr char kMagic[8] = {'R', 'P', 'R', 'O', 'U', 'T', 'E', '1'};
// 1: exact families, flat search. 2: adds the projection, the variance encoding and the
// persisted search structure.
constexpr uint32_t kVersion = 2;

enum class VarianceEncoding : uint8_t { kFloat = 0, kLog8 = 1 };

// A query (or stored place used as a query) in the index's stored space.
struct StoredQuery {
  std::vector<float> mean;      // raw stored-space mean (ỹ when compact)
  std::vector<float> variance;  // empty when the query has none
  std::vector<float> unit;      // the search vector: (mean / s) normalised
  double log_sum = 0;           // Σ log max(variance, floor)
};

}  // namespace

struct RouteIndex::Impl {
  Impl(int d, RouteIndexOptions o)
      : dim(d),
        stored_dim(o.projection ? o.projection->out_dim() : d),
        options(std::move(o)),
        codec(options.variance_floor),
        search(SearchStructure::Create(stored_dim, options.search)) {
    if (options.projection) scale = options.projection->search_scale();
  }
  int dim;
  int stored_dim;
  RouteIndexOptions options;
  VarianceCodec codec;
  std::vector<float> scale;  // search space = stored mean / scale (compact, whitened)
  std::unique_ptr<SearchStructure> search;  // owns the unit search vectors
  // The raw stored mean is unit ⊙ scale × norms[i], so the means are stored once.
  std::vector<float> norms;
  std::vector<float> variances;          // exact: size()×dim
  std::vector<uint8_t> variance_codes;   // compact: size()×stored_dim
  // Σ_d log max(σp², floor) per place: the only logarithms KL(q‖p) needs from the map
  // side, computed once at Add so a re-rank costs no d logarithms per pair.
  std::vector<double> log_variance_sums;
  std::vector<int64_t> timestamps;
  std::vector<radar::Pose2D> poses;
  std::vector<std::string> runs;
  mutable std::shared_mutex mutex;

  bool compact() const { return options.projection != nullptr; }
  float Scale(int k) const { return scale.empty() ? 1.0f : scale[k]; }

  absl::Status Validate(const Place& p, size_t which) const {
    auto where = [&] { return absl::StrCat("route index: place ", which, ": "); };
    if (static_cast<int>(p.mean.size()) != dim || static_cast<int>(p.variance.size()) != dim) {
      return absl::InvalidArgumentError(absl::StrCat(where(), "expected mean and variance of ",
                                                     dim, " floats, got ", p.mean.size(),
                                                     " and ", p.variance.size()));
    }
    return CheckFamily(p.mean.data(), p.variance.data(), dim, where());
  }

  // A validated input family (dim floats) in stored space.
  StoredQuery ToStored(const float* mean, const float* variance) const {
    StoredQuery q;
    if (compact()) {
      q.mean.resize(stored_dim);
      if (variance != nullptr) q.variance.resize(stored_dim);
      // The model id was checked when the index was created; queries are the route's.
      (void)options.projection->Project(options.projection->model_id(), mean, variance,
                                        q.mean.data(), variance ? q.variance.data() : nullptr);
    } else {
      q.mean.assign(mean, mean + dim);
      if (variance != nullptr) q.variance.assign(variance, variance + dim);
    }
    Finish(&q);
    return q;
  }

  void Finish(StoredQuery* q) const {
    q->unit.resize(stored_dim);
    double nn = 0;
    for (int k = 0; k < stored_dim; ++k) {
      q->unit[k] = q->mean[k] / Scale(k);
      nn += double(q->unit[k]) * q->unit[k];
    }
    // A projected mean can sit at the projection's centre; any direction is then as good.
    const float inv = nn > 0 ? static_cast<float>(1.0 / std::sqrt(nn)) : 0.0f;
    for (float& v : q->unit) v *= inv;
    q->log_sum = 0;
    for (float v : q->variance) q->log_sum += std::log(double(std::max(v, options.variance_floor)));
  }

  // The search vector of a raw stored-space mean: (mean / scale) normalised, and its norm.
  float ToUnit(const float* mean, float* unit) const {
    double nn = 0;
    for (int k = 0; k < stored_dim; ++k) {
      unit[k] = mean[k] / Scale(k);
      nn += double(unit[k]) * unit[k];
    }
    const float norm = static_cast<float>(std::sqrt(nn));
    const float inv = norm > 0 ? 1.0f / norm : 0.0f;
    for (int k = 0; k < stored_dim; ++k) unit[k] *= inv;
    return norm;
  }

  // Appends a place in stored space: its unit search vector (copied to `units_out` for
  // the structure), norm, and variances as floats or, compact, as codes.
  void AppendUnit(const float* unit, float norm, const float* variance, const uint8_t* codes,
                  const PlaceInfo& info, std::vector<float>* units_out) {
    units_out->insert(units_out->end(), unit, unit + stored_dim);
    norms.push_back(norm);
    double logs = 0;
    if (compact()) {
      for (int k = 0; k < stored_dim; ++k) {
        const uint8_t c = codes != nullptr ? codes[k] : codec.Encode(variance[k]);
        variance_codes.push_back(c);
        logs += std::log(double(codec.Decode(c)));
      }
    } else {
      variances.insert(variances.end(), variance, variance + stored_dim);
      for (int k = 0; k < stored_dim; ++k) {
        logs += std::log(double(std::max(variance[k], options.variance_floor)));
      }
    }
    log_variance_sums.push_back(logs);
    timestamps.push_back(info.timestamp_us);
    poses.push_back(info.pose);
    runs.push_back(info.run);
  }

  void AppendStored(const float* mean, const float* variance, const PlaceInfo& info,
                    std::vector<float>* units_out) {
    std::vector<float> unit(stored_dim);
    const float norm = ToUnit(mean, unit.data());
    AppendUnit(unit.data(), norm, variance, nullptr, info, units_out);
  }

  // Validated input places → stored, then into the search structure in one batch.
  void AppendPlaces(const std::vector<Place>& places) {
    std::vector<float> units;
    units.reserve(places.size() * stored_dim);
    for (const Place& p : places) {
      const PlaceInfo info{p.timestamp_us, p.pose, p.run};
      if (compact()) {
        StoredQuery q = ToStored(p.mean.data(), p.variance.data());
        AppendStored(q.mean.data(), q.variance.data(), info, &units);
      } else {
        AppendStored(p.mean.data(), p.variance.data(), info, &units);
      }
    }
    search->Add(static_cast<int64_t>(places.size()), units.data());
  }

  float VarianceOf(int64_t id, int k) const {
    return compact() ? codec.Decode(variance_codes[id * stored_dim + k])
                     : variances[id * stored_dim + k];
  }

  void RawMean(int64_t id, float* out) const {
    const float* unit = search->Vector(id);
    for (int k = 0; k < stored_dim; ++k) out[k] = unit[k] * Scale(k) * norms[id];
  }

  // KL(q‖p) = ½ [Σ log σp² − Σ log σq² + Σ (σq² + (μq − μp)²)/σp² − d], variances floored.
  float Kl(const StoredQuery& q, int64_t id, float* scratch) const {
    RawMean(id, scratch);
    const float floor = options.variance_floor;
    float s = 0;
    if (compact()) {
      const uint8_t* codes = variance_codes.data() + id * stored_dim;
      for (int k = 0; k < stored_dim; ++k) {
        const float dm = q.mean[k] - scratch[k];
        s += (std::max(q.variance[k], floor) + dm * dm) * codec.Inverse(codes[k]);
      }
    } else {
      const float* vp = variances.data() + id * stored_dim;
      for (int k = 0; k < stored_dim; ++k) {
        const float dm = q.mean[k] - scratch[k];
        s += (std::max(q.variance[k], floor) + dm * dm) / std::max(vp[k], floor);
      }
    }
    return static_cast<float>(0.5 * (log_variance_sums[id] - q.log_sum + s - stored_dim));
  }

  float CosineDistance(const StoredQuery& q, int64_t id) const {
    const float* unit = search->Vector(id);
    float dot = 0;
    for (int k = 0; k < stored_dim; ++k) dot += unit[k] * q.unit[k];
    return 1.0f - dot;
  }

  // A stored place as a query (compact: its decoded variances).
  StoredQuery PlaceAsQuery(int64_t id) const {
    StoredQuery q;
    q.mean.resize(stored_dim);
    RawMean(id, q.mean.data());
    q.variance.resize(stored_dim);
    for (int k = 0; k < stored_dim; ++k) q.variance[k] = VarianceOf(id, k);
    Finish(&q);
    return q;
  }

  absl::Status DistancesLocked(const StoredQuery& q, const std::vector<int64_t>& ids,
                               Rerank rerank, std::vector<float>* out) const {
    const int64_t n = static_cast<int64_t>(norms.size());
    std::vector<float> raw(stored_dim);
    out->resize(ids.size());
    for (size_t i = 0; i < ids.size(); ++i) {
      const int64_t id = ids[i];
      if (id < 0 || id >= n) {
        return absl::OutOfRangeError(
            absl::StrCat("route distances: place ", id, " not in [0, ", n, ")"));
      }
      (*out)[i] = rerank == Rerank::kKl ? Kl(q, id, raw.data()) : CosineDistance(q, id);
    }
    return absl::OkStatus();
  }

  absl::Status CheckId(int64_t id) const {
    const int64_t n = static_cast<int64_t>(norms.size());
    if (id < 0 || id >= n) {
      return absl::OutOfRangeError(absl::StrCat("route index: place ", id, " not in [0, ", n, ")"));
    }
    return absl::OkStatus();
  }

  std::vector<float> AllUnits() const {
    std::vector<float> units(norms.size() * stored_dim);
    for (size_t i = 0; i < norms.size(); ++i) {
      std::memcpy(units.data() + i * stored_dim, search->Vector(i), stored_dim * sizeof(float));
    }
    return units;
  }
};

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
  for (const std::string& r : m.runs) bytes += sizeof(std::string) + (r.size() > 15 ? r.capacity() : 0);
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
  return p;
}

absl::StatusOr<PlaceInfo> RouteIndex::GetPlaceInfo(int64_t id) const {
  std::shared_lock lock(impl_->mutex);
  if (auto s = impl_->CheckId(id); !s.ok()) return s;
  return PlaceInfo{impl_->timestamps[id], impl_->poses[id], impl_->runs[id]};
}

std::string RouteIndex::Serialize() const {
  std::shared_lock lock(impl_->mutex);
  const Impl& m = *impl_;
  const int sd = m.stored_dim;
  const uint64_t n = m.norms.size();
  ByteWriter w;
  w.Reserve(128 + n * (sd * (m.compact() ? 5 : 8) + 68));
  w.Bytes(kMagic, sizeof(kMagic));
  w.Put(kVersion);
  w.Put(static_cast<uint32_t>(m.dim));
  w.Put(n);
  w.Put(static_cast<uint32_t>(sd));
  w.Put(static_cast<uint8_t>(m.compact() ? VarianceEncoding::kLog8 : VarianceEncoding::kFloat));
  w.String(m.compact() ? m.options.projection->Serialize() : std::string());
  for (uint64_t i = 0; i < n; ++i) {
    w.Put(m.timestamps[i]);
    w.Put(m.poses[i].x);
    w.Put(m.poses[i].y);
    w.Put(m.poses[i].yaw);
    w.String(m.runs[i]);
    // The unit vector and norm exactly as held, so a reload is bit-identical.
    w.Put(m.norms[i]);
    w.Bytes(m.search->Vector(i), sd * sizeof(float));
    if (m.compact()) {
      w.Bytes(m.variance_codes.data() + i * sd, sd);
    } else {
      w.Bytes(m.variances.data() + i * sd, sd * sizeof(float));
    }
  }
  const SearchStructureOptions& so = m.search->options();
  w.Put(static_cast<uint8_t>(so.kind));
  w.Put(static_cast<int32_t>(so.hnsw_m));
  w.Put(static_cast<int32_t>(so.hnsw_ef_construction));
  w.Put(static_cast<int32_t>(so.hnsw_ef_search));
  w.Put(static_cast<int32_t>(so.ivf_nlist));
  w.Put(static_cast<int32_t>(so.ivf_nprobe));
  w.String(m.search->Serialize());
  return w.Finish();
}

absl::StatusOr<RouteIndex> RouteIndex::Deserialize(std::string_view bytes,
                                                   RouteIndexOptions options) {
  auto opened = ByteReader::Open(bytes, kMagic, "route index");
  if (!opened.ok()) return opened.status();
  ByteReader& r = *opened;
  uint32_t version = 0, dim = 0, stored_dim = 0;
  uint64_t n = 0;
  uint8_t encoding = 0;
  if (auto s = r.Get(&version, "version"); !s.ok()) return s;
  if (version != 1 && version != kVersion) {
    return absl::DataLossError(absl::StrCat("route index: version expected 1 or ", kVersion,
                                            ", got ", version));
  }
  if (auto s = r.Get(&dim, "dim"); !s.ok()) return s;
  if (auto s = r.Get(&n, "count"); !s.ok()) return s;
  if (dim == 0 || dim > (1u << 20)) {
    return absl::DataLossError(absl::StrCat("route index: implausible dim ", dim));
  }
  stored_dim = dim;
  options.projection.reset();
  if (version >= 2) {
    std::string projection_bytes;
    if (auto s = r.Get(&stored_dim, "stored dim"); !s.ok()) return s;
    if (auto s = r.Get(&encoding, "variance encoding"); !s.ok()) return s;
    if (auto s = r.String(&projection_bytes, "projection"); !s.ok()) return s;
    const bool compact = encoding == static_cast<uint8_t>(VarianceEncoding::kLog8);
    if (encoding > 1 || compact == projection_bytes.empty()) {
      return absl::DataLossError(absl::StrCat("route index: variance encoding ", int(encoding),
                                              " does not match its projection"));
    }
    if (compact) {
      auto projection = FamilyProjection::Deserialize(projection_bytes);
      if (!projection.ok()) return projection.status();
      if (projection->in_dim() != static_cast<int>(dim) ||
          projection->out_dim() != static_cast<int>(stored_dim)) {
        return absl::DataLossError("route index: projection sizes differ from the index's");
      }
      options.model_id = projection->model_id();
      options.projection = std::make_shared<const FamilyProjection>(std::move(*projection));
    } else if (stored_dim != dim) {
      return absl::DataLossError(absl::StrCat("route index: exact index stores ", stored_dim,
                                              " of ", dim, " dims"));
    }
  }
  const bool compact = options.projection != nullptr;
  const size_t variance_bytes = compact ? stored_dim : stored_dim * sizeof(float);
  // Each place needs at least its fixed fields and family: reject impossible counts
  // before allocating for them.
  if (n > r.remaining() / (variance_bytes + stored_dim * sizeof(float) + 36 + (version >= 2 ? 4 : 0))) {
    return absl::DataLossError(absl::StrCat("route index: ", n, " places cannot fit in ",
                                            r.remaining(), " bytes"));
  }
  SearchStructureOptions flat;  // the structure is read after the places
  RouteIndexOptions staging = options;
  staging.search = flat;
  RouteIndex index(1);
  index.impl_ = std::make_unique<Impl>(static_cast<int>(dim), staging);
  Impl& m = *index.impl_;
  std::vector<float> units;
  units.reserve(n * stored_dim);
  std::vector<float> mean(stored_dim), unit(stored_dim), variance(stored_dim);
  std::vector<uint8_t> codes(stored_dim);
  for (uint64_t i = 0; i < n; ++i) {
    PlaceInfo info;
    if (auto s = r.Get(&info.timestamp_us, "timestamp"); !s.ok()) return s;
    if (auto s = r.Get(&info.pose.x, "pose.x"); !s.ok()) return s;
    if (auto s = r.Get(&info.pose.y, "pose.y"); !s.ok()) return s;
    if (auto s = r.Get(&info.pose.yaw, "pose.yaw"); !s.ok()) return s;
    if (auto s = r.String(&info.run, "run"); !s.ok()) return s;
    float norm = 0;
    if (version >= 2) {
      if (auto s = r.Get(&norm, "norm"); !s.ok()) return s;
      if (auto s = r.GetBytes(unit.data(), stored_dim * sizeof(float), "unit mean"); !s.ok()) return s;
      double nn = 0;
      for (float v : unit) nn += double(v) * v;
      // Unit length (or zero: a compact mean at the projection's centre), norm bounded.
      if (!std::isfinite(nn) || (std::fabs(nn - 1) > 1e-3 && nn != 0) || !std::isfinite(norm) ||
          norm < 0 || norm > 1e6f) {
        return absl::DataLossError(absl::StrCat("route index: place ", i,
                                                ": search vector of squared length ", nn,
                                                " and norm ", norm, " is not a stored mean"));
      }
      for (uint32_t k = 0; k < stored_dim; ++k) mean[k] = unit[k] * m.Scale(k) * norm;
    } else {
      if (auto s = r.GetBytes(mean.data(), stored_dim * sizeof(float), "mean"); !s.ok()) return s;
    }
    if (compact) {
      if (auto s = r.GetBytes(codes.data(), stored_dim, "variance codes"); !s.ok()) return s;
      // ỹ = P(μ − c) with unit rows, ‖μ‖ ≤ 1 and ‖c‖ ≤ 1: no component beyond 2.
      for (uint32_t k = 0; k < stored_dim; ++k) {
        if (!(std::fabs(mean[k]) <= 2.01f)) {
          return absl::DataLossError(absl::StrCat("route index: place ", i, ": projected mean[",
                                                  k, "] = ", mean[k], " out of range"));
        }
      }
    } else {
      if (auto s = r.GetBytes(variance.data(), stored_dim * sizeof(float), "variance"); !s.ok()) {
        return s;
      }
      if (auto s = CheckFamily(mean.data(), variance.data(), stored_dim,
                               absl::StrCat("route index: place ", i, ": "));
          !s.ok()) {
        return s;
      }
    }
    if (version >= 2) {
      m.AppendUnit(unit.data(), norm, variance.data(), compact ? codes.data() : nullptr, info,
                   &units);
    } else {
      m.AppendStored(mean.data(), variance.data(), info, &units);
    }
  }
  SearchStructureOptions search;  // version 1: flat
  std::string structure_bytes;
  if (version >= 2) {
    uint8_t kind = 0;
    int32_t v[5];
    if (auto s = r.Get(&kind, "search kind"); !s.ok()) return s;
    for (int32_t& x : v) {
      if (auto s = r.Get(&x, "search parameters"); !s.ok()) return s;
    }
    if (kind > static_cast<uint8_t>(SearchKind::kIvf)) {
      return absl::DataLossError(absl::StrCat("route index: unknown search kind ", int(kind)));
    }
    search.kind = static_cast<SearchKind>(kind);
    search.hnsw_m = v[0];
    search.hnsw_ef_construction = v[1];
    search.hnsw_ef_search = v[2];
    search.ivf_nlist = v[3];
    search.ivf_nprobe = v[4];
    if (auto s = r.String(&structure_bytes, "search structure"); !s.ok()) return s;
  }
  if (r.remaining() != 0) {
    return absl::DataLossError(absl::StrCat("route index: ", r.remaining(),
                                            " trailing bytes after ", n, " places"));
  }
  auto structure = SearchStructure::Deserialize(static_cast<int>(stored_dim),
                                                static_cast<int64_t>(n), units.data(), search,
                                                structure_bytes);
  if (!structure.ok()) return structure.status();
  m.search = std::move(*structure);
  m.options.search = search;
  return index;
}

absl::Status RouteIndex::Save(const std::string& path) const {
  const std::string bytes = Serialize();
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  if (!f) return absl::UnavailableError(absl::StrCat(path, ": cannot open for writing"));
  f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  f.close();
  if (!f) return absl::DataLossError(absl::StrCat(path, ": write failed"));
  return absl::OkStatus();
}

absl::StatusOr<RouteIndex> RouteIndex::Load(const std::string& path, RouteIndexOptions options) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return absl::NotFoundError(absl::StrCat(path, ": cannot open"));
  std::stringstream ss;
  ss << f.rdbuf();
  auto index = Deserialize(ss.str(), options);
  if (!index.ok()) {
    return absl::Status(index.status().code(), absl::StrCat(path, ": ", index.status().message()));
  }
  return index;
}

}  // namespace radarplace::place
