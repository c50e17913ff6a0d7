// RouteStore's start-up half: loading every route, recovering a lost CURRENT, and
// quarantining a route that fails its checks (route_store.h).
#include <algorithm>
#include <filesystem>
#include <system_error>
#include <vector>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "server/route_files.h"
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

absl::Status RouteStore::LoadAll() {
  auto entries = env_->ListDir(routes_dir_);
  if (!entries.ok()) return entries.status();
  std::sort(entries->begin(), entries->end(),
            [](const DirEntry& a, const DirEntry& b) { return a.name < b.name; });
  for (const DirEntry& entry : *entries) {
    const std::string& name = entry.name;
    const std::string path = (fs::path(routes_dir_) / name).string();
    if (absl::StartsWith(name, kDeletedPrefix) || absl::StartsWith(name, kTempPrefix)) {
      env_->RemoveAll(path).IgnoreError();  // an interrupted delete
      continue;
    }
    if (!entry.is_directory || !ValidateName(name, "route").ok()) {
      spdlog::warn("route store: ignoring {}", path);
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
  return absl::OkStatus();
}

absl::StatusOr<std::shared_ptr<const RouteSnapshot>> RouteStore::LoadVersion(
    const std::string& route_id, const std::string& version_dir_name) const {
  const fs::path version_dir = fs::path(RouteDir(route_id)) / version_dir_name;
  const std::string manifest_path = (version_dir / kManifestFile).string();
  std::string manifest;
  if (absl::Status s = env_->ReadFile(manifest_path, &manifest); !s.ok()) {
    return absl::DataLossError(absl::StrCat("route ", route_id, ": ", s.message()));
  }
  auto snapshot = std::make_shared<RouteSnapshot>();
  auto info = ParseManifest(manifest, route_id, manifest_path);
  if (!info.ok()) return info.status();
  snapshot->info = std::move(*info);
  const std::string index_path = (version_dir / kIndexFile).string();
  std::string bytes;
  if (absl::Status s = env_->ReadFile(index_path, &bytes); !s.ok()) {
    return absl::DataLossError(absl::StrCat("route ", route_id, ": ", s.message()));
  }
  if (absl::Status s = CheckIndexChecksum(snapshot->info, bytes, index_path); !s.ok()) return s;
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
  absl::Status read = env_->ReadFile((dir / kCurrent).string(), &current);
  std::string version_dir_name;
  if (absl::IsNotFound(read)) {
    // No CURRENT: either a first upload that never committed (only temporary folders,
    // or a version renamed into place just before the crash) or a lost CURRENT file.
    // A complete version folder is adopted — it holds a whole, checksummed version —
    // and anything else is never deleted unless it is only temporary leftovers.
    std::vector<std::string> versions;
    bool only_temporary = true;
    auto entries = env_->ListDir(dir.string());
    if (!entries.ok()) return entries.status();
    for (const DirEntry& entry : *entries) {
      if (IsVersionDirName(entry.name) && entry.is_directory) versions.push_back(entry.name);
      if (!absl::StartsWith(entry.name, kTempPrefix)) only_temporary = false;
    }
    if (only_temporary) {
      spdlog::warn("route store: {} holds only an interrupted first upload; removing it",
                   dir.string());
      env_->RemoveAll(dir.string()).IgnoreError();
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
      if (absl::Status s = env_->WriteFileAtomically((dir / kCurrent).string(), name + "\n");
          !s.ok()) {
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
    auto named = ParseCurrent(current, (dir / kCurrent).string());
    if (!named.ok()) return named.status();
    version_dir_name = std::move(*named);
    if (!env_->IsDirectory((dir / version_dir_name).string())) {
      return absl::DataLossError(absl::StrCat((dir / kCurrent).string(), ": names ",
                                              version_dir_name, ", which is not a folder of ",
                                              dir.string()));
    }
  }
  auto snapshot = LoadVersion(route_id, version_dir_name);
  if (!snapshot.ok()) return snapshot.status();
  // Versions other than the live one are leftovers of interrupted or superseded writes.
  if (auto entries = env_->ListDir(dir.string()); entries.ok()) {
    for (const DirEntry& entry : *entries) {
      if (entry.name != kCurrent && entry.name != version_dir_name) {
        env_->RemoveAll((dir / entry.name).string()).IgnoreError();
      }
    }
  }
  return snapshot;
}

}  // namespace radarplace::server
