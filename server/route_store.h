// The MapService's routes: one immutable snapshot per route (its index over the
// places' families plus the route's description), persisted under a data directory.
//
// Readers take a shared_ptr to the current snapshot and search it without locks while
// a writer builds the next version beside it; publishing swaps the pointer, so a
// reader sees the old route or the new one, never a mixture. Writers to one route are
// serialised by that route's writer lock; different routes commit in parallel.
//
// On disk:  <data_dir>/routes/<route_id>/CURRENT            names the live version
//           <data_dir>/routes/<route_id>/v<version>/index.bin  places, means, variances, poses
//           <data_dir>/routes/<route_id>/v<version>/manifest.json   the RouteInfo
// A version is written into a temporary directory, fsync'd, renamed into place, and
// only then named by CURRENT (itself replaced by an fsync'd rename). A crash at any
// point leaves the previous version live; leftovers are removed at the next Open. A
// failed write, fsync or rename before CURRENT's rename leaves the previous version
// live and removes what the commit wrote; once CURRENT names the new version, the
// commit stands (published and reported OK) even if the final directory sync fails,
// since a restart would serve it.
// CURRENT must name a version folder of its own route; a manifest must carry its
// folder's route id and the checksum of its index. A route that fails any check is
// quarantined (reported by Unavailable(), not served, left on disk untouched) while
// the other routes serve; a committed version folder is never deleted by recovery.
//
// Thread-safe: every method may be called concurrently.
#pragma once

#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"
#include "lib/common/env.h"
#include "lib/place/route_index.h"
#include "radarplace/v1/map.pb.h"
#include "server/calibration.h"
#include "server/route_index_policy.h"

namespace radarplace::server {

class ServerMetrics;

// One published version of a route. Never modified after publication.
struct RouteSnapshot {
  v1::RouteInfo info;
  std::shared_ptr<const place::RouteIndex> index;
};

// A completed teach-run upload, ready to commit.
struct TeachRun {
  v1::TeachRunHeader header;
  std::string model_id;
  int dim = 0;
  std::vector<place::Place> places;  // in time order, each with header.run_name as run
};

struct RouteStoreOptions {
  CalibrationOptions calibration;
  RouteIndexPolicy index;
  // Every file operation goes through this (tests inject faults); null = Env::Default().
  Env* env = nullptr;
};

class RouteStore {
 public:
  // Loads every route under data_dir/routes (creating the folders as needed) and
  // removes leftovers of interrupted writes. Errors name the route and file.
  static absl::StatusOr<std::unique_ptr<RouteStore>> Open(const std::string& data_dir,
                                                           const RouteStoreOptions& options,
                                                           ServerMetrics* metrics);

  // The current snapshot, or null when the route does not exist.
  std::shared_ptr<const RouteSnapshot> Get(const std::string& route_id) const;
  // All current snapshots, ordered by route id.
  std::vector<std::shared_ptr<const RouteSnapshot>> List() const;

  // Builds the next version (the old places plus the run's, or only the run's when
  // header.replace), calibrates if asked, persists it, then publishes it. Errors leave
  // the route as it was: FAILED_PRECONDITION for a model/dim mismatch with the route or
  // an uncalibratable run, ALREADY_EXISTS for a run name the route has,
  // INVALID_ARGUMENT for bad places, INTERNAL for I/O.
  absl::StatusOr<std::shared_ptr<const RouteSnapshot>> Commit(TeachRun run);

  // Routes found on disk at Open that could not be loaded (route id → reason, ordered by
  // id): left untouched and not served. A replacing upload or a Delete clears one.
  std::vector<std::pair<std::string, std::string>> Unavailable() const;
  std::optional<std::string> UnavailableReason(const std::string& route_id) const;

  // Removes the route (served or unavailable) from memory and disk. false when it did
  // not exist.
  absl::StatusOr<bool> Delete(const std::string& route_id);

  int num_routes() const;
  int64_t num_places() const;

 private:
  RouteStore(std::string data_dir, RouteStoreOptions options, ServerMetrics* metrics);
  absl::Status LoadAll();
  // The live version of a route (null when it never committed), recovering a lost
  // CURRENT from a complete version folder; DATA_LOSS naming the file otherwise.
  absl::StatusOr<std::shared_ptr<const RouteSnapshot>> LoadRoute(const std::string& route_id);
  // One version folder: manifest (route id, checksum) and index, cross-checked.
  absl::StatusOr<std::shared_ptr<const RouteSnapshot>> LoadVersion(
      const std::string& route_id, const std::string& version_dir_name) const;
  absl::Status Persist(const RouteSnapshot& snapshot, const std::string& index_bytes);
  // The largest N of the route's v<N> (or .tmp-v<N>) folders on disk; 0 when none.
  uint64_t HighestVersionOnDisk(const std::string& route_id) const;
  std::shared_ptr<std::mutex> WriterLock(const std::string& route_id);
  std::string RouteDir(const std::string& route_id) const;
  void UpdateGauges() const;

  std::string data_dir_;
  std::string routes_dir_;
  RouteStoreOptions options_;
  Env* env_;
  ServerMetrics* metrics_;

  mutable std::mutex mutex_;  // guards the maps below (not the snapshots: immutable)
  std::map<std::string, std::shared_ptr<const RouteSnapshot>> routes_;
  std::map<std::string, std::shared_ptr<std::mutex>> writer_locks_;
  std::map<std::string, std::string> quarantined_;  // route id → why it could not load
};

// [A-Za-z0-9._-]{1,128}, not starting with '.'. INVALID_ARGUMENT names `field`.
absl::Status ValidateName(const std::string& value, const std::string& field);

}  // namespace radarplace::server
