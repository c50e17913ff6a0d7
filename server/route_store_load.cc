// RouteStore's start-up half: loading every route, recovering a lost CURRENT, and
// quarantining a route that fails its checks (route_store.h).
#include <google/protobuf/util/json_util.h>

#include <algorithm>
#include <filesystem>
#include <system_error>
#include <vector>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "server/durable_file.h"
#include "server/grpc_status.h"
#include "server/route_store.h"
#include "server/route_store_layout.h"
#include "spdlog/spdlog.h"

namespace fs = std::filesystem;

namespace radarplace::server {

using route_layout::kCurrent;
using route_layout::kIndexFile;
using route_layout::kManifestFile;
using route_layout::kTempPrefix;
using route_layout::kDeletedPrefix;
using route_layout::IsVersionDirName;
using route_layout::IndexChecksum;

absl::Status RouteStore::LoadAll() {
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(routes_dir_, ec)) {
    const std::string name = entry.path().filename().string();
    if (absl::StartsWith(name, kDeletedPrefix) || absl::StartsWith(name, kTempPrefix)) {
      fs::remove_all(entry.path(), ec);  // an interrupted delete
      continue;
    }
    if (!entry.is_directory() || !ValidateName(name, "route").ok()) {
      spdlog::warn("route store: ignoring {}", entry.path().string());
      continue;
    }
    auto snapshot = LoadRoute(name);
    if (!snapshot.ok()) {
      // One unreadable route must not keep the others offline: it is left on disk as
      // it is, reported, and not served.
      spdlog::error("route store: route {} is unavailable (kept on disk, not served): {}", name,
                    std::string(snapshot.status().message()));
      quarantined_[name] = std::string(snapshot.status().message());
      continue;
    }
    if (*snapshot == nullptr) continue;  // never committed
    routes_[name] = *snapshot;
    spdlog::info("route store: loaded route {} version {} ({} places)", name,
                 (*snapshot)->info.version(), (*snapshot)->info.num_places());
  }
  if (ec) return absl::InternalError(absl::StrCat(routes_dir_, ": ", ec.message()));
  return absl::OkStatus();
}

absl::StatusOr<std::shared_ptr<const RouteSnapshot>> RouteStore::LoadVersion(
    const std::string& route_id, const std::string& version_dir_name) const {
  const fs::path version_dir = fs::path(RouteDir(route_id)) / version_dir_name;
  const std::string manifest_path = (version_dir / kManifestFile).string();
  std::string manifest;
  if (absl::Status s = ReadFile(manifest_path, &manifest); !s.ok()) {
    return absl::DataLossError(absl::StrCat("route ", route_id, ": ", s.message()));
  }
  auto snapshot = std::make_shared<RouteSnapshot>();
  auto parsed = google::protobuf::util::JsonStringToMessage(manifest, &snapshot->info);
  if (!parsed.ok()) {
    return absl::DataLossError(absl::StrCat(manifest_path, ": ", parsed.ToString()));
  }
  if (snapshot->info.route_id() != route_id) {
    return absl::DataLossError(absl::StrCat(manifest_path, ": route_id ",
                                            QuoteUserString(snapshot->info.route_id()),
                                            " does not match its folder \"", route_id, "\""));
  }
  const std::string index_path = (version_dir / kIndexFile).string();
  std::string bytes;
  if (absl::Status s = ReadFile(index_path, &bytes); !s.ok()) {
    return absl::DataLossError(absl::StrCat("route ", route_id, ": ", s.message()));
  }
  // Versions written before checksums were recorded have none to check.
  if (!snapshot->info.index_checksum().empty() &&
      IndexChecksum(bytes) != snapshot->info.index_checksum()) {
    return absl::DataLossError(absl::StrCat(index_path, ": checksum ", IndexChecksum(bytes),
                                            ", the manifest records ",
                                            QuoteUserString(snapshot->info.index_checksum())));
  }
  auto index = place::RouteIndex::Deserialize(bytes);
  if (!index.ok()) {
    return absl::DataLossError(absl::StrCat(index_path, ": ", index.status().message()));
  }
  if (index->size() != snapshot->info.num_places() ||
      static_cast<uint32_t>(index->dim()) != snapshot->info.dim()) {
    return absl::DataLossError(absl::StrCat(
        index_path, ": holds ", index->size(), " places of dim ", index->dim(),
        ", manifest says ", snapshot->info.num_places(), " of dim ", snapshot->info.dim()));
  }
  DescribeIndex(*index, &snapshot->info);
  snapshot->index = std::make_shared<const place::RouteIndex>(std::move(*index));
  return std::shared_ptr<const RouteSnapshot>(std::move(snapshot));
}

absl::StatusOr<std::shared_ptr<const RouteSnapshot>> RouteStore::LoadRoute(
    const std::string& route_id) {
  const fs::path dir = RouteDir(route_id);
  std::string current;
  absl::Status read = ReadFile((dir / kCurrent).string(), &current);
  std::error_code ec;
  std::string version_dir_name;
  if (absl::IsNotFound(read)) {
    // No CURRENT: either a first upload that never committed (only temporary folders,
    // or a version renamed into place just before the crash) or a lost CURRENT file.
    // A complete version folder is adopted — it holds a whole, checksummed version —
    // and anything else is never deleted unless it is only temporary leftovers.
    std::vector<std::string> versions;
    bool only_temporary = true;
    for (const auto& entry : fs::directory_iterator(dir, ec)) {
      const std::string name = entry.path().filename().string();
      if (IsVersionDirName(name) && entry.is_directory()) versions.push_back(name);
      if (!absl::StartsWith(name, kTempPrefix)) only_temporary = false;
    }
    if (ec) return absl::InternalError(absl::StrCat(dir.string(), ": ", ec.message()));
    if (only_temporary) {
      spdlog::warn("route store: {} holds only an interrupted first upload; removing it",
                   dir.string());
      fs::remove_all(dir, ec);
      return std::shared_ptr<const RouteSnapshot>();
    }
    std::sort(versions.rbegin(), versions.rend());
    std::string why = "no version folder";
    for (const std::string& name : versions) {
      auto snapshot = LoadVersion(route_id, name);
      if (!snapshot.ok()) {
        why = std::string(snapshot.status().message());
        continue;
      }
      spdlog::warn("route store: {} has no {}; adopting its complete version {}", dir.string(),
                   kCurrent, name);
      if (absl::Status s = WriteFileAtomically((dir / kCurrent).string(), name + "\n"); !s.ok()) {
        return s;
      }
      version_dir_name = name;
      break;
    }
    if (version_dir_name.empty()) {
      return absl::DataLossError(absl::StrCat((dir / kCurrent).string(),
                                              ": missing, and no version folder loads (", why,
                                              ")"));
    }
  } else if (!read.ok()) {
    return read;
  } else {
    version_dir_name = std::string(absl::StripAsciiWhitespace(current));
    if (!IsVersionDirName(version_dir_name)) {
      return absl::DataLossError(absl::StrCat(
          (dir / kCurrent).string(), ": expected the name of a version folder of this route ",
          "(like v00000001), got ", QuoteUserString(version_dir_name)));
    }
    if (!fs::is_directory(dir / version_dir_name, ec)) {
      return absl::DataLossError(absl::StrCat((dir / kCurrent).string(), ": names ",
                                              version_dir_name, ", which is not a folder of ",
                                              dir.string()));
    }
  }
  auto snapshot = LoadVersion(route_id, version_dir_name);
  if (!snapshot.ok()) return snapshot.status();
  // Versions other than the live one are leftovers of interrupted or superseded writes.
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    if (name != kCurrent && name != version_dir_name) fs::remove_all(entry.path(), ec);
  }
  return snapshot;
}

}  // namespace radarplace::server
