// SequenceFilter's state as bytes (SaveState / RestoreState): a versioned, checksummed
// little-endian record of the belief and the bookkeeping a replay needs.
#include <cstring>
#include <string>
#include <string_view>

#include "absl/strings/str_cat.h"
#include "lib/common/fnv1a.h"
#include "lib/sequence/sequence_filter.h"

namespace radarplace::sequence {
namespace {

constexpr char kStateMagic[8] = {'R', 'P', 'S', 'E', 'Q', 'S', 'T', '1'};

template <typename T>
void Put(std::string* out, const T& v) {
  out->append(reinterpret_cast<const char*>(&v), sizeof(T));
}

class StateReader {
 public:
  explicit StateReader(std::string_view b) : bytes_(b) {}
  template <typename T>
  bool Get(T* v) {
    if (bytes_.size() - pos_ < sizeof(T)) return false;
    std::memcpy(v, bytes_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return true;
  }
  bool GetString(std::string* s, uint32_t n) {
    if (bytes_.size() - pos_ < n) return false;
    s->assign(bytes_.data() + pos_, n);
    pos_ += n;
    return true;
  }
  size_t pos() const { return pos_; }

 private:
  std::string_view bytes_;
  size_t pos_ = 0;
};

uint64_t Checksum(std::string_view data) {
  return Fnv1a(data.data(), data.size(), kStoredChecksumBasis);
}

}  // namespace

std::string SequenceFilter::SaveState() const {
  std::string out(kStateMagic, sizeof kStateMagic);
  Put(&out, static_cast<uint32_t>(route_id_.size()));
  out += route_id_;
  Put(&out, static_cast<int64_t>(track_->num_cells()));
  Put(&out, static_cast<uint8_t>(started_));
  Put(&out, last_timestamp_us_);
  Put(&out, sequence_);
  Put(&out, static_cast<int32_t>(scans_since_global_));
  Put(&out, static_cast<uint8_t>(search_next_));
  Put(&out, static_cast<uint8_t>(tracking_));
  Put(&out, belief_.background);
  Put(&out, belief_.off_route);
  Put(&out, static_cast<uint64_t>(belief_.sparse.size()));
  for (const Hypothesis& h : belief_.sparse) {
    Put(&out, h.state);
    Put(&out, h.mass);
  }
  Put(&out, static_cast<uint64_t>(speed_track_.size()));
  for (const SpeedSample& s : speed_track_) {
    Put(&out, s.timestamp_us);
    Put(&out, s.cell);
    Put(&out, s.direction);
  }
  Put(&out, Checksum(out));
  return out;
}

absl::Status SequenceFilter::RestoreState(std::string_view bytes) {
  if (bytes.size() < sizeof kStateMagic + 8 ||
      std::memcmp(bytes.data(), kStateMagic, sizeof kStateMagic) != 0) {
    return absl::DataLossError("filter state: not a sequence filter state (bad magic)");
  }
  uint64_t stored_sum;
  std::memcpy(&stored_sum, bytes.data() + bytes.size() - 8, 8);
  if (stored_sum != Checksum(bytes.substr(0, bytes.size() - 8))) {
    return absl::DataLossError("filter state: checksum mismatch (corrupted or truncated)");
  }
  StateReader r(bytes.substr(sizeof kStateMagic, bytes.size() - 8 - sizeof kStateMagic));
  uint32_t id_len;
  std::string id;
  int64_t cells;
  uint8_t started, search_next, tracking;
  int32_t since_global;
  int64_t last_ts, sequence;
  Belief b;
  uint64_t n;
  bool ok = r.Get(&id_len) && r.GetString(&id, id_len) && r.Get(&cells) && r.Get(&started) &&
            r.Get(&last_ts) && r.Get(&sequence) && r.Get(&since_global) &&
            r.Get(&search_next) && r.Get(&tracking) && r.Get(&b.background) &&
            r.Get(&b.off_route) && r.Get(&n);
  if (!ok) return absl::DataLossError("filter state: truncated header");
  if (id != route_id_) {
    return absl::FailedPreconditionError(absl::StrCat("filter state: route_id \"", id,
                                                      "\", this filter follows \"", route_id_, "\""));
  }
  if (cells != track_->num_cells()) {
    return absl::FailedPreconditionError(absl::StrCat(
        "filter state: saved over ", cells, " cells, the route now has ", track_->num_cells()));
  }
  if (n > static_cast<uint64_t>(2 * cells)) return absl::DataLossError("filter state: too many hypotheses");
  for (uint64_t i = 0; i < n; ++i) {
    Hypothesis h;
    if (!r.Get(&h.state) || !r.Get(&h.mass)) return absl::DataLossError("filter state: truncated belief");
    if (h.state < 0 || h.state >= 2 * cells || !std::isfinite(h.mass)) {
      return absl::DataLossError("filter state: hypothesis out of range");
    }
    b.sparse.push_back(h);
  }
  std::vector<SpeedSample> speed;
  if (!r.Get(&n) || n > 4096) return absl::DataLossError("filter state: truncated speed track");
  for (uint64_t i = 0; i < n; ++i) {
    SpeedSample s;
    if (!r.Get(&s.timestamp_us) || !r.Get(&s.cell) || !r.Get(&s.direction)) {
      return absl::DataLossError("filter state: truncated speed track");
    }
    if (s.cell < 0 || s.cell >= cells) return absl::DataLossError("filter state: cell out of range");
    speed.push_back(s);
  }
  belief_ = std::move(b);
  started_ = started != 0;
  last_timestamp_us_ = last_ts;
  sequence_ = sequence;
  scans_since_global_ = since_global;
  search_next_ = search_next != 0;
  tracking_ = tracking != 0;
  speed_track_ = std::move(speed);
  return absl::OkStatus();
}

}  // namespace radarplace::sequence
