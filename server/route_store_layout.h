// The route store's on-disk names and the checks both its writer (route_store.cc) and
// its loader (route_store_load.cc) apply: file names, version folder names, the index
// checksum. Internal to server/.
#pragma once

#include <algorithm>
#include <cstdint>
#include <string>

#include "absl/strings/ascii.h"
#include "absl/strings/str_format.h"
#include "absl/strings/string_view.h"
#include "lib/common/fnv1a.h"

namespace radarplace::server::route_layout {

inline constexpr char kCurrent[] = "CURRENT";
inline constexpr char kIndexFile[] = "index.bin";
inline constexpr char kManifestFile[] = "manifest.json";
inline constexpr char kTempPrefix[] = ".tmp-";
inline constexpr char kDeletedPrefix[] = ".deleted-";

inline std::string VersionDirName(uint64_t version) { return absl::StrFormat("v%08d", version); }

// "v" and eight or more digits: what VersionDirName writes, and all CURRENT may name.
inline bool IsVersionDirName(const std::string& name) {
  if (name.size() < 9 || name[0] != 'v') return false;
  return std::all_of(name.begin() + 1, name.end(),
                     [](char c) { return absl::ascii_isdigit(static_cast<unsigned char>(c)); });
}

// FNV-1a 64 of a version's index file, as RouteInfo.index_checksum stores it.
inline std::string IndexChecksum(absl::string_view bytes) {
  return absl::StrFormat("%016x", Fnv1a(bytes.data(), bytes.size(), kStoredChecksumBasis));
}

}  // namespace radarplace::server::route_layout
