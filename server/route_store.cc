#include "server/route_store.h"

#include <google/protobuf/util/json_util.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <cstdlib>
#include <system_error>
#include <thread>

#include "absl/strings/ascii.h"
#include "absl/strings/escaping.h"
#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "server/grpc_status.h"
#include "server/metrics.h"
#include "server/route_store_layout.h"
#include "spdlog/spdlog.h"

namespace fs = std::filesystem;

namespace radarplace::server {

using route_layout::kCurrent;
using route_layout::kIndexFile;
using route_layout::kManifestFile;
using route_layout::kTempPrefix;
using route_layout::kDeletedPrefix;
using route_layout::VersionDirName;
using route_layout::IndexChecksum;

namespace {

int64_t NowUnixMs() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

v1::TeachRunInfo DescribeRun(const std::string& name, const std::vector<place::Place>& places) {
  v1::TeachRunInfo run;
  run.set_name(name);
  run.set_num_places(places.size());
  if (!places.empty()) {
    run.set_first_timestamp_us(places.front().timestamp_us);
    run.set_last_timestamp_us(places.back().timestamp_us);
  }
  double length = 0;
  for (size_t i = 1; i < places.size(); ++i) {
    length += std::hypot(places[i].pose.x - places[i - 1].pose.x,
                         places[i].pose.y - places[i - 1].pose.y);
  }
  run.set_length_m(length);
  return run;
}

// A deep copy of an index (snapshots are immutable, so a new version starts from one).
absl::StatusOr<place::RouteIndex> CopyIndex(const place::RouteIndex& index) {
  return place::RouteIndex::Deserialize(index.Serialize(), index.options());
}

// Test failpoint: RADARPLACE_TEST_COMMIT_DELAY_MS holds every commit this long between
// its version folder being in place and CURRENT naming it, so a crash test can kill the
// server inside the commit window. Unset (always, outside tests): no delay.
void CommitWindowFailpoint() {
  static const int delay_ms = [] {
    const char* v = std::getenv("RADARPLACE_TEST_COMMIT_DELAY_MS");
    int ms = 0;
    return v != nullptr && absl::SimpleAtoi(v, &ms) && ms > 0 ? ms : 0;
  }();
  if (delay_ms > 0) std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms));
}

}  // namespace

absl::Status ValidateName(const std::string& value, const std::string& field) {
  if (value.empty() || value.size() > 128) {
    return absl::InvalidArgumentError(
        absl::StrCat(field, ": expected 1..128 characters, got ", value.size()));
  }
  if (value[0] == '.') {
    return absl::InvalidArgumentError(absl::StrCat(field, ": must not start with '.'"));
  }
  for (char c : value) {
    if (!absl::ascii_isalnum(static_cast<unsigned char>(c)) && c != '.' && c != '_' && c != '-') {
      return absl::InvalidArgumentError(
          absl::StrCat(field, ": only [A-Za-z0-9._-] allowed, got ", QuoteUserString(value)));
    }
  }
  return absl::OkStatus();
}

RouteStore::RouteStore(std::string data_dir, RouteStoreOptions options, ServerMetrics* metrics)
    : data_dir_(std::move(data_dir)),
      routes_dir_((fs::path(data_dir_) / "routes").string()),
      options_(std::move(options)),
      env_(options_.env != nullptr ? options_.env : Env::Default()),
      metrics_(metrics) {}

absl::StatusOr<std::unique_ptr<RouteStore>> RouteStore::Open(const std::string& data_dir,
                                                             const RouteStoreOptions& options,
                                                             ServerMetrics* metrics) {
  if (data_dir.empty()) return absl::InvalidArgumentError("--data-dir: required for the map service");
  std::unique_ptr<RouteStore> store(new RouteStore(data_dir, options, metrics));
  if (absl::Status s = store->env_->CreateDirs(store->routes_dir_); !s.ok()) {
    return absl::Status(s.code(), absl::StrCat("--data-dir: ", s.message()));
  }
  if (absl::Status s = store->LoadAll(); !s.ok()) return s;
  store->UpdateGauges();
  return store;
}

std::string RouteStore::RouteDir(const std::string& route_id) const {
  return (fs::path(routes_dir_) / route_id).string();
}

absl::Status RouteStore::Persist(const RouteSnapshot& snapshot, const std::string& index_bytes) {
  const std::string& route_id = snapshot.info.route_id();
  const std::string dir = RouteDir(route_id);
  const std::string version_name = VersionDirName(snapshot.info.version());
  const std::string temp = (fs::path(dir) / (kTempPrefix + version_name)).string();
  const std::string final_dir = (fs::path(dir) / version_name).string();
  const std::string current_path = (fs::path(dir) / kCurrent).string();
  if (absl::Status s = env_->CreateDirs(dir); !s.ok()) return s;
  // A failed write leaves nothing behind: the space goes back at once (after ENOSPC the
  // next upload must not fail for the last one's leftovers), and a version folder that
  // CURRENT does not name is removed. Never the live version: Commit numbers a version
  // above every folder on disk, so CURRENT cannot already name it.
  bool renamed = false;
  auto names_this_version = [&] {
    std::string current;
    return env_->ReadFile(current_path, &current).ok() &&
           absl::StripAsciiWhitespace(current) == version_name;
  };
  auto clean_up = [&](absl::Status failure) {
    env_->RemoveAll(temp).IgnoreError();
    if (renamed && !names_this_version()) env_->RemoveAll(final_dir).IgnoreError();
    return failure;
  };
  env_->RemoveAll(temp).IgnoreError();
  if (absl::Status s = env_->CreateDirs(temp); !s.ok()) return clean_up(s);

  const std::string index_path = (fs::path(temp) / kIndexFile).string();
  if (absl::Status s = env_->WriteFile(index_path, index_bytes, /*sync=*/true); !s.ok()) {
    return clean_up(s);
  }
  std::string manifest;
  google::protobuf::util::JsonPrintOptions json;
  json.add_whitespace = true;
  json.preserve_proto_field_names = true;
  auto printed = google::protobuf::util::MessageToJsonString(snapshot.info, &manifest, json);
  if (!printed.ok()) return clean_up(absl::InternalError(printed.ToString()));
  const std::string manifest_path = (fs::path(temp) / kManifestFile).string();
  if (absl::Status s = env_->WriteFile(manifest_path, manifest, /*sync=*/true); !s.ok()) {
    return clean_up(s);
  }
  if (absl::Status s = env_->SyncPath(temp); !s.ok()) return clean_up(s);
  env_->RemoveAll(final_dir).IgnoreError();
  if (absl::Status s = env_->Rename(temp, final_dir); !s.ok()) return clean_up(s);
  renamed = true;
  if (absl::Status s = env_->SyncPath(dir); !s.ok()) return clean_up(s);
  CommitWindowFailpoint();
  // The commit point: CURRENT's rename makes it name the new version.
  bool committed = false;
  absl::Status current = env_->WriteFileAtomically(current_path, version_name + "\n", &committed);
  if (!current.ok() && !committed) return clean_up(current);
  if (!current.ok()) {
    // CURRENT names the new version, but its folder's sync failed: the version is what
    // a restart serves, so it is what this server serves too.
    spdlog::warn("route {}: version {} committed, but syncing {} failed: {}", route_id,
                 version_name, dir, std::string(current.message()));
  }
  auto entries = env_->ListDir(dir);
  if (entries.ok()) {
    for (const DirEntry& entry : *entries) {
      if (entry.name != kCurrent && entry.name != version_name) {
        env_->RemoveAll((fs::path(dir) / entry.name).string()).IgnoreError();
      }
    }
  }
  return absl::OkStatus();
}

uint64_t RouteStore::HighestVersionOnDisk(const std::string& route_id) const {
  uint64_t highest = 0;
  auto entries = env_->ListDir(RouteDir(route_id));
  if (!entries.ok()) return 0;
  for (const DirEntry& entry : *entries) {
    std::string name = entry.name;
    if (absl::StartsWith(name, kTempPrefix)) name = name.substr(std::string(kTempPrefix).size());
    uint64_t version = 0;
    if (route_layout::IsVersionDirName(name) && absl::SimpleAtoi(name.substr(1), &version)) {
      highest = std::max(highest, version);
    }
  }
  return highest;
}

std::shared_ptr<const RouteSnapshot> RouteStore::Get(const std::string& route_id) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = routes_.find(route_id);
  return it == routes_.end() ? nullptr : it->second;
}

std::vector<std::shared_ptr<const RouteSnapshot>> RouteStore::List() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<std::shared_ptr<const RouteSnapshot>> out;
  for (const auto& [id, snapshot] : routes_) out.push_back(snapshot);
  return out;
}

std::shared_ptr<std::mutex> RouteStore::WriterLock(const std::string& route_id) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto& slot = writer_locks_[route_id];
  if (!slot) slot = std::make_shared<std::mutex>();
  return slot;
}

absl::StatusOr<std::shared_ptr<const RouteSnapshot>> RouteStore::Commit(TeachRun run) {
  const v1::TeachRunHeader& header = run.header;
  const std::string& route_id = header.route_id();
  if (absl::Status s = ValidateName(route_id, "header.route_id"); !s.ok()) return s;
  if (absl::Status s = ValidateName(header.run_name(), "header.run_name"); !s.ok()) return s;
  if (run.places.empty()) return absl::InvalidArgumentError("places: the teach run has none");
  if (run.dim <= 0) return absl::InvalidArgumentError("places: embedding dimension unknown");

  auto writer = WriterLock(route_id);
  std::lock_guard<std::mutex> write_lock(*writer);
  if (auto reason = UnavailableReason(route_id); reason.has_value() && !header.replace()) {
    return absl::FailedPreconditionError(absl::StrCat(
        "header.route_id: route \"", route_id, "\" is unavailable (", *reason,
        "); repair or delete it, or upload with replace=true"));
  }
  std::shared_ptr<const RouteSnapshot> old = header.replace() ? nullptr : Get(route_id);
  std::shared_ptr<const RouteSnapshot> previous = Get(route_id);

  auto next = std::make_shared<RouteSnapshot>();
  const int64_t now = NowUnixMs();
  if (old) {
    if (old->info.model_id() != run.model_id) {
      return absl::FailedPreconditionError(absl::StrCat(
          "model_id: route \"", route_id, "\" was built with model \"", old->info.model_id(),
          "\", this run's embeddings come from ", QuoteUserString(run.model_id),
          " (send replace=true to rebuild)"));
    }
    if (static_cast<int>(old->info.dim()) != run.dim) {
      return absl::FailedPreconditionError(absl::StrCat("embedding dim: route \"", route_id,
                                                        "\" has ", old->info.dim(), ", run has ",
                                                        run.dim));
    }
    for (const auto& existing : old->info.runs()) {
      if (existing.name() == header.run_name()) {
        return absl::AlreadyExistsError(absl::StrCat("header.run_name: route \"", route_id,
                                                     "\" already has a run \"", header.run_name(),
                                                     "\""));
      }
    }
    next->info = old->info;
  } else {
    next->info.set_route_id(route_id);
    next->info.set_model_id(run.model_id);
    next->info.set_dim(run.dim);
    next->info.set_created_unix_ms(now);
  }
  // Above every version on disk too: a quarantined route being replaced still has the
  // folder its CURRENT names, which must never be overwritten in place.
  next->info.set_version(
      std::max<uint64_t>(previous ? previous->info.version() : 0, HighestVersionOnDisk(route_id)) +
      1);
  next->info.set_updated_unix_ms(now);
  *next->info.add_runs() = DescribeRun(header.run_name(), run.places);

  if (header.calibrate()) {
    auto calibration = CalibrateFromRun(run.places, run.dim, options_.calibration);
    if (!calibration.ok()) return calibration.status();
    next->info.mutable_thresholds()->set_max_kl(calibration->max_kl);
    next->info.mutable_thresholds()->set_max_uncertainty(calibration->max_uncertainty);
    spdlog::info("route {}: calibrated from run {} ({} held out): max_kl {:.4g}, max_uncertainty {:.4g}",
                 route_id, header.run_name(), calibration->held_out, calibration->max_kl,
                 calibration->max_uncertainty);
  } else if (header.thresholds().max_kl() != 0 || header.thresholds().max_uncertainty() != 0) {
    if (!(header.thresholds().max_kl() >= 0) || !(header.thresholds().max_uncertainty() >= 0) ||
        !std::isfinite(header.thresholds().max_kl()) ||
        !std::isfinite(header.thresholds().max_uncertainty())) {
      return absl::InvalidArgumentError("header.thresholds: expected finite values >= 0");
    }
    *next->info.mutable_thresholds() = header.thresholds();
  }

  absl::StatusOr<place::RouteIndex> index =
      old ? CopyIndex(*old->index) : NewRouteIndex(options_.index, run.model_id, run.dim);
  if (!index.ok()) return index.status();
  const size_t added = run.places.size();
  if (absl::Status s = index->AddBatch(std::move(run.places)); !s.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("places: ", s.message()));
  }
  if (ApplySearchPolicy(options_.index, &*index)) {
    spdlog::info("route {}: search structure now {} ({} places)", route_id,
                 place::SearchKindName(index->search_options().kind), index->size());
  }
  next->info.set_num_places(index->size());
  DescribeIndex(*index, &next->info);
  const std::string index_bytes = index->Serialize();
  next->info.set_index_checksum(IndexChecksum(index_bytes));
  next->index = std::make_shared<const place::RouteIndex>(std::move(*index));

  if (absl::Status s = Persist(*next, index_bytes); !s.ok()) {
    spdlog::error("route {}: persisting version {} failed, keeping version {}: {}", route_id,
                  next->info.version(), previous ? previous->info.version() : 0, std::string(s.message()));
    return s;
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    routes_[route_id] = next;
    quarantined_.erase(route_id);
  }
  UpdateGauges();
  spdlog::info("route {}: committed version {} (+{} places from run {}, {} total)", route_id,
               next->info.version(), added, header.run_name(), next->info.num_places());
  return std::shared_ptr<const RouteSnapshot>(next);
}

absl::StatusOr<bool> RouteStore::Delete(const std::string& route_id) {
  if (absl::Status s = ValidateName(route_id, "route_id"); !s.ok()) return s;
  auto writer = WriterLock(route_id);
  std::lock_guard<std::mutex> write_lock(*writer);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    const bool served = routes_.erase(route_id) > 0;
    const bool unavailable = quarantined_.erase(route_id) > 0;
    if (!served && !unavailable) return false;
  }
  // Rename first (atomic), then remove at leisure: a crash mid-removal leaves a
  // ".deleted-" folder that Open cleans up, never a half-deleted live route.
  const std::string dir = RouteDir(route_id);
  const std::string graveyard =
      (fs::path(routes_dir_) / absl::StrCat(kDeletedPrefix, route_id, "-", NowUnixMs())).string();
  if (absl::Status s = env_->Rename(dir, graveyard); !s.ok()) {
    spdlog::error("route {}: rename for delete failed: {}", route_id, std::string(s.message()));
  } else {
    env_->SyncPath(routes_dir_).IgnoreError();
    env_->RemoveAll(graveyard).IgnoreError();
  }
  UpdateGauges();
  spdlog::info("route {}: deleted", route_id);
  return true;
}

std::optional<std::string> RouteStore::UnavailableReason(const std::string& route_id) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = quarantined_.find(route_id);
  if (it == quarantined_.end()) return std::nullopt;
  return it->second;
}

std::vector<std::pair<std::string, std::string>> RouteStore::Unavailable() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return {quarantined_.begin(), quarantined_.end()};
}

int RouteStore::num_routes() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return static_cast<int>(routes_.size());
}

int64_t RouteStore::num_places() const {
  std::lock_guard<std::mutex> lock(mutex_);
  int64_t total = 0;
  for (const auto& [id, snapshot] : routes_) total += snapshot->info.num_places();
  return total;
}

void RouteStore::UpdateGauges() const {
  if (metrics_) {
    metrics_->SetRoutes(num_routes(), num_places(), static_cast<int>(Unavailable().size()));
  }
}

}  // namespace radarplace::server
