// RouteIndex's binary image: writing it, and reading it back with every field checked
// (route_index.h describes the format's guarantees).
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "lib/common/env.h"
#include "lib/place/byte_image.h"
#include "lib/place/family_bounds.h"
#include "lib/place/route_index.h"
#include "lib/place/route_index_impl.h"

namespace radarplace::place {

namespace {

constexpr char kMagic[8] = {'R', 'P', 'R', 'O', 'U', 'T', 'E', '1'};
// 1: exact families, flat search. 2: adds the projection, the variance encoding and the
// persisted search structure. 3: adds each place's verification descriptor.
constexpr uint32_t kVersion = 3;

enum class VarianceEncoding : uint8_t { kFloat = 0, kLog8 = 1 };

}  // namespace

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
    w.String(m.scan_contexts[i]);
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
  if (version < 1 || version > kVersion) {
    return absl::DataLossError(absl::StrCat("route index: version expected 1 to ", kVersion,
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
  if (n > r.remaining() / (variance_bytes + stored_dim * sizeof(float) + 36 + (version >= 2 ? 4 : 0) +
                          (version >= 3 ? 4 : 0))) {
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
    if (version >= 3) {
      if (auto s = r.String(&info.scan_context, "scan context"); !s.ok()) return s;
      if (info.scan_context.size() > kMaxScanContextBytes) {
        return absl::DataLossError(absl::StrCat("route index: place ", i, ": scan context of ",
                                                info.scan_context.size(), " bytes"));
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
    if (auto s = CheckSearchOptions(search); !s.ok()) {
      return absl::DataLossError(absl::StrCat("route index: search parameters: ", s.message()));
    }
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
  return Env::Default()->WriteFileAtomically(path, Serialize());
}

absl::StatusOr<RouteIndex> RouteIndex::Load(const std::string& path, RouteIndexOptions options) {
  std::string bytes;
  if (absl::Status s = Env::Default()->ReadFile(path, &bytes); !s.ok()) return s;
  auto index = Deserialize(bytes, options);
  if (!index.ok()) {
    return absl::Status(index.status().code(), absl::StrCat(path, ": ", index.status().message()));
  }
  return index;
}

}  // namespace radarplace::place
