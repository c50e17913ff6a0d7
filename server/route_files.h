// What a route folder's small files say, parsed and checked without touching the disk:
// CURRENT (which version is live) and a version's manifest.json (its RouteInfo), the
// first bytes of a route the loader trusts nothing about. Shared by the route store's
// loader and the fuzz target for these parsers. No gRPC dependency.
#pragma once

#include <string>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "radarplace/v1/map.pb.h"

namespace radarplace::server {

// The version folder CURRENT names ("v" and eight or more digits, surrounding
// whitespace ignored). DATA_LOSS naming `path` and quoting what it holds otherwise.
absl::StatusOr<std::string> ParseCurrent(absl::string_view contents, const std::string& path);

// A manifest's RouteInfo, which must belong to the folder of route `route_id`.
// DATA_LOSS naming `path` when it is not JSON of a RouteInfo or names another route.
absl::StatusOr<v1::RouteInfo> ParseManifest(absl::string_view json, const std::string& route_id,
                                            const std::string& path);

// OK when `index_bytes` has the checksum `info` records (or `info` records none, as
// manifests written before checksums did); DATA_LOSS naming `index_path` otherwise.
absl::Status CheckIndexChecksum(const v1::RouteInfo& info, absl::string_view index_bytes,
                                const std::string& index_path);

}  // namespace radarplace::server
