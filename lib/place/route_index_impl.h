// RouteIndex's state and the stored-space arithmetic both its halves use: the search
// and update side (route_index.cc) and the image reader/writer (route_index_image.cc).
// Internal to lib/place.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstring>
#include <memory>
#include <shared_mutex>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "lib/place/family_bounds.h"
#include "lib/place/route_index.h"
#include "lib/place/search_structure.h"
#include "lib/place/variance_codec.h"

namespace radarplace::place {

// A query (or stored place used as a query) in the index's stored space.
struct StoredQuery {
  std::vector<float> mean;      // raw stored-space mean (ỹ when compact)
  std::vector<float> variance;  // empty when the query has none
  std::vector<float> unit;      // the search vector: (mean / s) normalised
  double log_sum = 0;           // Σ log max(variance, floor)
};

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
  std::vector<std::string> scan_contexts;  // Place::scan_context, "" where none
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
    if (p.scan_context.size() > kMaxScanContextBytes) {
      return absl::InvalidArgumentError(absl::StrCat(where(), "scan_context of ",
                                                     p.scan_context.size(), " bytes, at most ",
                                                     kMaxScanContextBytes));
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
    scan_contexts.push_back(info.scan_context);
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
      const PlaceInfo info{p.timestamp_us, p.pose, p.run, p.scan_context};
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

}  // namespace radarplace::place
