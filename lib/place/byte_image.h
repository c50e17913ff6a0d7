// The binary image format shared by lib/place's files (route indices, projections):
// an 8-byte magic, little-endian fields, and a trailing FNV-1a 64 checksum of
// everything before it. ByteReader::Open checks magic and checksum before any field is
// read, so a parser only ever sees bytes its writer produced; each read still names
// what it was reading and where when the image is short. Internal to lib/place.
#pragma once

#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"
#include "lib/common/fnv1a.h"

namespace radarplace::place {

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__,
              "place images are little-endian; add byte swapping for this host");

inline uint64_t Fnv1a64(const char* data, size_t n) {
  return Fnv1a(data, n, kStoredChecksumBasis);
}

class ByteWriter {
 public:
  template <typename T>
  void Put(const T& v) {
    out_.append(reinterpret_cast<const char*>(&v), sizeof(T));
  }
  void Bytes(const void* data, size_t n) { out_.append(static_cast<const char*>(data), n); }
  void String(const std::string& s) {
    Put(static_cast<uint32_t>(s.size()));
    out_.append(s);
  }
  void Floats(const std::vector<float>& v) { Bytes(v.data(), v.size() * sizeof(float)); }
  void Reserve(size_t n) { out_.reserve(n); }
  // The bytes as written, for a section nested in an image whose Finish checksums it.
  std::string Section() { return std::move(out_); }
  // The image with its checksum appended.
  std::string Finish() {
    Put(Fnv1a64(out_.data(), out_.size()));
    return std::move(out_);
  }

 private:
  std::string out_;
};

class ByteReader {
 public:
  // The body of an image after its magic, once magic and checksum are verified.
  // DATA_LOSS "<what>: ..." otherwise.
  static absl::StatusOr<ByteReader> Open(std::string_view bytes, const char (&magic)[8],
                                         const char* what) {
    if (bytes.size() < sizeof(magic) + sizeof(uint64_t) ||
        std::memcmp(bytes.data(), magic, sizeof(magic)) != 0) {
      return absl::DataLossError(absl::StrCat(what, ": not a ", what, " image (bad magic)"));
    }
    uint64_t stored = 0;
    std::memcpy(&stored, bytes.data() + bytes.size() - sizeof(uint64_t), sizeof(uint64_t));
    const std::string_view body = bytes.substr(0, bytes.size() - sizeof(uint64_t));
    if (Fnv1a64(body.data(), body.size()) != stored) {
      return absl::DataLossError(
          absl::StrCat(what, ": checksum mismatch (corrupted or truncated image)"));
    }
    ByteReader r(body, what);
    r.pos_ = sizeof(magic);
    return r;
  }

  // A section of an image already opened (its bytes vouched for by that image's
  // checksum): no magic or checksum of its own.
  static ByteReader Section(std::string_view bytes, const char* what) {
    return ByteReader(bytes, what);
  }

  template <typename T>
  absl::Status Get(T* v, const char* field) {
    return GetBytes(v, sizeof(T), field);
  }
  absl::Status GetBytes(void* dst, size_t n, const char* field) {
    if (bytes_.size() - pos_ < n) {
      return absl::DataLossError(absl::StrCat(what_, ": truncated reading ", field, " at byte ",
                                              pos_, " (need ", n, ", have ",
                                              bytes_.size() - pos_, ")"));
    }
    std::memcpy(dst, bytes_.data() + pos_, n);
    pos_ += n;
    return absl::OkStatus();
  }
  absl::Status String(std::string* s, const char* field) {
    uint32_t n = 0;
    if (auto st = Get(&n, field); !st.ok()) return st;
    if (n > remaining()) {
      return absl::DataLossError(absl::StrCat(what_, ": implausible length ", n, " of ", field));
    }
    s->resize(n);
    return GetBytes(s->data(), n, field);
  }
  absl::Status Floats(std::vector<float>* v, size_t n, const char* field) {
    if (n > remaining() / sizeof(float)) {
      return absl::DataLossError(absl::StrCat(what_, ": truncated reading ", field, " (need ",
                                              n, " floats, have ", remaining(), " bytes)"));
    }
    v->resize(n);
    return GetBytes(v->data(), n * sizeof(float), field);
  }
  absl::Status ExpectEnd() const {
    if (pos_ == bytes_.size()) return absl::OkStatus();
    return absl::DataLossError(absl::StrCat(what_, ": ", bytes_.size() - pos_, " trailing bytes"));
  }
  size_t pos() const { return pos_; }
  size_t remaining() const { return bytes_.size() - pos_; }
  size_t size() const { return bytes_.size(); }

 private:
  ByteReader(std::string_view bytes, const char* what) : bytes_(bytes), what_(what) {}
  std::string_view bytes_;
  const char* what_;
  size_t pos_ = 0;
};

}  // namespace radarplace::place
