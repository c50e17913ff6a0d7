#include "lib/place/route_index.h"

#include <faiss/IndexFlat.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <mutex>
#include <shared_mutex>
#include <sstream>

#include "absl/strings/str_cat.h"
#include "lib/place/family_bounds.h"

namespace radarplace::place {

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__,
              "route index images are little-endian; add byte swapping for this host");

namespace {

constexpr char kMagic[8] = {'R', 'P', 'R', 'O', 'U', 'T', 'E', '1'};
constexpr uint32_t kVersion = 1;

uint64_t Fnv1a(const char* data, size_t n) {
  uint64_t h = 1469598103934665603ull;
  for (size_t i = 0; i < n; ++i) {
    h ^= static_cast<unsigned char>(data[i]);
    h *= 1099511628211ull;
  }
  return h;
}

template <typename T>
void Put(std::string* out, const T& v) {
  out->append(reinterpret_cast<const char*>(&v), sizeof(T));
}

// Reads fixed-size values from a byte image, failing with the offset on truncation.
class Reader {
 public:
  explicit Reader(std::string_view bytes) : bytes_(bytes) {}
  template <typename T>
  absl::Status Get(T* v, const char* what) {
    return GetBytes(v, sizeof(T), what);
  }
  absl::Status GetBytes(void* dst, size_t n, const char* what) {
    if (bytes_.size() - pos_ < n) {
      return absl::DataLossError(absl::StrCat("route index: truncated reading ", what,
                                              " at byte ", pos_, " (need ", n, ", have ",
                                              bytes_.size() - pos_, ")"));
    }
    std::memcpy(dst, bytes_.data() + pos_, n);
    pos_ += n;
    return absl::OkStatus();
  }
  size_t pos() const { return pos_; }

 private:
  std::string_view bytes_;
  size_t pos_ = 0;
};

}  // namespace

struct RouteIndex::Impl {
  Impl(int d, RouteIndexOptions o) : dim(d), options(o), faiss_index(d) {}
  int dim;
  RouteIndexOptions options;
  // FAISS holds the unit-length means (inner product = cosine); the raw mean is that
  // times `norms[i]`, so the means are stored once.
  faiss::IndexFlatIP faiss_index;
  std::vector<float> norms;
  std::vector<float> variances;  // size()×dim
  // Σ_d log max(σp², floor) per place: the only logarithms KL(q‖p) needs from the map
  // side, computed once at Add so a re-rank costs divisions, not d logarithms per pair.
  std::vector<double> log_variance_sums;
  std::vector<int64_t> timestamps;
  std::vector<radar::Pose2D> poses;
  std::vector<std::string> runs;
  mutable std::shared_mutex mutex;

  absl::Status Validate(const Place& p, size_t which) const {
    auto where = [&] { return absl::StrCat("route index: place ", which, ": "); };
    if (static_cast<int>(p.mean.size()) != dim || static_cast<int>(p.variance.size()) != dim) {
      return absl::InvalidArgumentError(absl::StrCat(where(), "expected mean and variance of ",
                                                     dim, " floats, got ", p.mean.size(),
                                                     " and ", p.variance.size()));
    }
    return CheckFamily(p.mean.data(), p.variance.data(), dim, where());
  }

  void AppendUnlocked(const Place& p) {
    double nn = 0;
    for (float v : p.mean) nn += double(v) * v;
    const float norm = static_cast<float>(std::sqrt(nn));
    std::vector<float> unit(p.mean);
    for (float& v : unit) v /= norm;
    faiss_index.add(1, unit.data());
    norms.push_back(norm);
    variances.insert(variances.end(), p.variance.begin(), p.variance.end());
    double logs = 0;
    for (float v : p.variance) logs += std::log(double(std::max(v, options.variance_floor)));
    log_variance_sums.push_back(logs);
    timestamps.push_back(p.timestamp_us);
    poses.push_back(p.pose);
    runs.push_back(p.run);
  }

  // KL(q‖p) = ½ [Σ log σp² − Σ log σq² + Σ (σq² + (μq − μp)²)/σp² − d], variances floored;
  // `query_log_sum` is Σ log max(σq², floor), computed once per search.
  float Kl(const float* mean_q, const float* var_q, double query_log_sum, int64_t id,
           float* scratch) const {
    RawMean(id, scratch);
    const float* vp = variances.data() + id * dim;
    const float floor = options.variance_floor;
    float s = 0;
    for (int k = 0; k < dim; ++k) {
      const float dm = mean_q[k] - scratch[k];
      s += (std::max(var_q[k], floor) + dm * dm) / std::max(vp[k], floor);
    }
    return static_cast<float>(0.5 * (log_variance_sums[id] - query_log_sum + s - dim));
  }

  void RawMean(int64_t id, float* out) const {
    const float* unit = faiss_index.get_xb() + id * dim;
    for (int k = 0; k < dim; ++k) out[k] = unit[k] * norms[id];
  }
};

RouteIndex::RouteIndex(int dim, RouteIndexOptions options)
    : impl_(std::make_unique<Impl>(std::max(1, dim), options)) {}
RouteIndex::~RouteIndex() = default;
RouteIndex::RouteIndex(RouteIndex&&) noexcept = default;
RouteIndex& RouteIndex::operator=(RouteIndex&&) noexcept = default;

int RouteIndex::dim() const { return impl_->dim; }
const RouteIndexOptions& RouteIndex::options() const { return impl_->options; }
size_t RouteIndex::size() const {
  std::shared_lock lock(impl_->mutex);
  return impl_->norms.size();
}

absl::Status RouteIndex::Add(Place place) {
  std::unique_lock lock(impl_->mutex);
  if (auto s = impl_->Validate(place, impl_->norms.size()); !s.ok()) return s;
  impl_->AppendUnlocked(place);
  return absl::OkStatus();
}

absl::Status RouteIndex::AddBatch(std::vector<Place> places) {
  std::unique_lock lock(impl_->mutex);
  for (size_t i = 0; i < places.size(); ++i) {
    if (auto s = impl_->Validate(places[i], impl_->norms.size() + i); !s.ok()) return s;
  }
  for (const Place& p : places) impl_->AppendUnlocked(p);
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
  double nn = 0;
  for (int k = 0; k < d; ++k) nn += double(mean[k]) * mean[k];
  std::vector<float> unit(mean, mean + d);
  for (float& v : unit) v /= static_cast<float>(std::sqrt(nn));

  std::shared_lock lock(impl_->mutex);
  const int64_t n = static_cast<int64_t>(impl_->norms.size());
  std::vector<Candidate> result;
  if (n == 0) return result;
  const int64_t k = std::min<int64_t>(std::max(options.num_candidates, options.top_k), n);
  std::vector<float> sims(k);
  std::vector<faiss::Index::idx_t> ids(k);
  omp_set_num_threads(std::max(1, options.faiss_threads));  // this thread's OpenMP only
  impl_->faiss_index.search(1, unit.data(), k, sims.data(), ids.data());

  double query_log_sum = 0;
  if (variance != nullptr) {
    for (int j = 0; j < d; ++j) {
      query_log_sum += std::log(double(std::max(variance[j], impl_->options.variance_floor)));
    }
  }
  std::vector<float> raw(d);
  result.reserve(k);
  for (int64_t c = 0; c < k; ++c) {
    if (ids[c] < 0) continue;
    Candidate cand;
    cand.place_id = ids[c];
    cand.cosine_distance = 1.0f - sims[c];
    if (variance != nullptr) cand.kl = impl_->Kl(mean, variance, query_log_sum, ids[c], raw.data());
    cand.timestamp_us = impl_->timestamps[ids[c]];
    cand.pose = impl_->poses[ids[c]];
    cand.run = impl_->runs[ids[c]];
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
  const int d = impl_->dim;
  if (rerank == Rerank::kKl && variance == nullptr) {
    return absl::InvalidArgumentError("route distances: KL needs the query variance");
  }
  if (auto s = CheckFamily(mean, variance, d, "route distances: query "); !s.ok()) return s;
  double nn = 0;
  for (int k = 0; k < d; ++k) nn += double(mean[k]) * mean[k];
  const float inv_norm = static_cast<float>(1.0 / std::sqrt(nn));
  double query_log_sum = 0;
  if (rerank == Rerank::kKl) {
    for (int j = 0; j < d; ++j) {
      query_log_sum += std::log(double(std::max(variance[j], impl_->options.variance_floor)));
    }
  }
  std::shared_lock lock(impl_->mutex);
  const int64_t n = static_cast<int64_t>(impl_->norms.size());
  std::vector<float> raw(d);
  out->resize(ids.size());
  for (size_t i = 0; i < ids.size(); ++i) {
    const int64_t id = ids[i];
    if (id < 0 || id >= n) {
      return absl::OutOfRangeError(absl::StrCat("route distances: place ", id, " not in [0, ", n, ")"));
    }
    if (rerank == Rerank::kKl) {
      (*out)[i] = impl_->Kl(mean, variance, query_log_sum, id, raw.data());
    } else {
      const float* unit = impl_->faiss_index.get_xb() + id * d;
      float dot = 0;
      for (int k = 0; k < d; ++k) dot += unit[k] * mean[k];
      (*out)[i] = 1.0f - dot * inv_norm;
    }
  }
  return absl::OkStatus();
}

absl::StatusOr<Place> RouteIndex::GetPlace(int64_t id) const {
  std::shared_lock lock(impl_->mutex);
  const int64_t n = static_cast<int64_t>(impl_->norms.size());
  if (id < 0 || id >= n) {
    return absl::OutOfRangeError(absl::StrCat("route index: place ", id, " not in [0, ", n, ")"));
  }
  const int d = impl_->dim;
  Place p;
  p.mean.resize(d);
  impl_->RawMean(id, p.mean.data());
  p.variance.assign(impl_->variances.begin() + id * d, impl_->variances.begin() + (id + 1) * d);
  p.timestamp_us = impl_->timestamps[id];
  p.pose = impl_->poses[id];
  p.run = impl_->runs[id];
  return p;
}

std::string RouteIndex::Serialize() const {
  std::shared_lock lock(impl_->mutex);
  const int d = impl_->dim;
  const uint64_t n = impl_->norms.size();
  std::string out;
  out.reserve(64 + n * (2 * d * sizeof(float) + 64));
  out.append(kMagic, sizeof(kMagic));
  Put(&out, kVersion);
  Put(&out, static_cast<uint32_t>(d));
  Put(&out, n);
  std::vector<float> raw(d);
  for (uint64_t i = 0; i < n; ++i) {
    Put(&out, impl_->timestamps[i]);
    Put(&out, impl_->poses[i].x);
    Put(&out, impl_->poses[i].y);
    Put(&out, impl_->poses[i].yaw);
    Put(&out, static_cast<uint32_t>(impl_->runs[i].size()));
    out.append(impl_->runs[i]);
    impl_->RawMean(i, raw.data());
    out.append(reinterpret_cast<const char*>(raw.data()), d * sizeof(float));
    out.append(reinterpret_cast<const char*>(impl_->variances.data() + i * d), d * sizeof(float));
  }
  Put(&out, Fnv1a(out.data(), out.size()));
  return out;
}

absl::StatusOr<RouteIndex> RouteIndex::Deserialize(std::string_view bytes,
                                                   RouteIndexOptions options) {
  if (bytes.size() < sizeof(kMagic) + sizeof(uint64_t) ||
      std::memcmp(bytes.data(), kMagic, sizeof(kMagic)) != 0) {
    return absl::DataLossError("route index: not a route index image (bad magic)");
  }
  uint64_t stored_sum;
  std::memcpy(&stored_sum, bytes.data() + bytes.size() - sizeof(uint64_t), sizeof(uint64_t));
  const std::string_view body = bytes.substr(0, bytes.size() - sizeof(uint64_t));
  if (Fnv1a(body.data(), body.size()) != stored_sum) {
    return absl::DataLossError("route index: checksum mismatch (corrupted or truncated image)");
  }
  Reader r(body);
  char magic[8];
  uint32_t version = 0, dim = 0;
  uint64_t n = 0;
  if (auto s = r.GetBytes(magic, 8, "magic"); !s.ok()) return s;
  if (auto s = r.Get(&version, "version"); !s.ok()) return s;
  if (version != kVersion) {
    return absl::DataLossError(absl::StrCat("route index: version expected ", kVersion, ", got ",
                                            version));
  }
  if (auto s = r.Get(&dim, "dim"); !s.ok()) return s;
  if (auto s = r.Get(&n, "count"); !s.ok()) return s;
  if (dim == 0 || dim > (1u << 20)) {
    return absl::DataLossError(absl::StrCat("route index: implausible dim ", dim));
  }
  RouteIndex index(static_cast<int>(dim), options);
  std::vector<Place> places;
  for (uint64_t i = 0; i < n; ++i) {
    Place p;
    uint32_t run_len = 0;
    if (auto s = r.Get(&p.timestamp_us, "timestamp"); !s.ok()) return s;
    if (auto s = r.Get(&p.pose.x, "pose.x"); !s.ok()) return s;
    if (auto s = r.Get(&p.pose.y, "pose.y"); !s.ok()) return s;
    if (auto s = r.Get(&p.pose.yaw, "pose.yaw"); !s.ok()) return s;
    if (auto s = r.Get(&run_len, "run length"); !s.ok()) return s;
    if (run_len > body.size()) return absl::DataLossError("route index: implausible run length");
    p.run.resize(run_len);
    if (auto s = r.GetBytes(p.run.data(), run_len, "run"); !s.ok()) return s;
    p.mean.resize(dim);
    p.variance.resize(dim);
    if (auto s = r.GetBytes(p.mean.data(), dim * sizeof(float), "mean"); !s.ok()) return s;
    if (auto s = r.GetBytes(p.variance.data(), dim * sizeof(float), "variance"); !s.ok()) return s;
    places.push_back(std::move(p));
  }
  if (r.pos() != body.size()) {
    return absl::DataLossError(absl::StrCat("route index: ", body.size() - r.pos(),
                                            " trailing bytes after ", n, " places"));
  }
  if (auto s = index.AddBatch(std::move(places)); !s.ok()) return s;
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
