// The fleet client: what a vehicle or an operator uses to talk to radarplace.
//
// It holds one Connection per map shard (and one to an embedding server for
// GetModelInfo) and sends every route call to the shards that own the route
// (ShardMap). With replication R > 1 a route lives on R shards: uploads and deletes
// go to every replica, reads and localizations to one (round-robin), failing over to
// the next replica on UNAVAILABLE. Calls retry on UNAVAILABLE with exponential
// backoff; every other status is returned as the server gave it, with the call,
// route and target added to the message. No libtorch, no FAISS: only gRPC,
// protobuf and lib/radar.
//
// Thread-safe: all methods may be called concurrently.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "client/connection.h"
#include "client/localize_session.h"
#include "client/shard_map.h"
#include "radarplace/v1/embedding.pb.h"
#include "radarplace/v1/map.pb.h"

namespace radarplace::client {

struct ClientOptions {
  // Map shards, each a gRPC target ("host:port", "dns:///name:port"). One is the
  // common case; with several, routes are spread over them (ShardMap).
  std::vector<std::string> map_targets;
  // Optional placement file pinning routes to shards (see shard_map.h).
  std::string placement_path;
  // Where GetModelInfo goes; empty = the first map target (one binary serving both).
  std::string embedding_target;
  // Shards per route (1 = no replicas); at most the number of map targets.
  int replication = 1;
  ConnectionOptions connection;
};

// Teach places, read one at a time so an upload never holds the whole run in memory.
// Read may be called again from index 0 when an upload is retried.
class TeachPlaceSource {
 public:
  virtual ~TeachPlaceSource() = default;
  virtual size_t size() const = 0;
  virtual absl::Status Read(size_t index, v1::TeachPlace* place) = 0;
};

struct UploadProgress {
  size_t places_sent = 0;
  size_t places_total = 0;
  uint64_t bytes_sent = 0;
  int attempt = 1;
};
using UploadProgressFn = std::function<void(const UploadProgress&)>;

struct ListedRoute {
  v1::RouteInfo route;              // as the first shard (in shard order) reported it
  std::vector<std::string> shards;  // every shard that holds it
  // Not held by exactly the shards the shard map assigns (after a shard was added or
  // removed, or a placement changed): calls will not find it where it is.
  bool misplaced = false;
};

struct RouteListing {
  std::vector<ListedRoute> routes;     // from every shard that answered, sorted by id
  std::vector<absl::Status> failures;  // one per shard that did not answer
};

class RadarplaceClient {
 public:
  // Errors: no targets, duplicated targets, a bad placement file.
  static absl::StatusOr<std::unique_ptr<RadarplaceClient>> Create(const ClientOptions& options);

  const ShardMap& shards() const { return shard_map_; }
  // The connection to the primary shard of `route_id`.
  const Connection& ShardFor(const std::string& route_id) const;
  // Every owner's connection, primary first.
  std::vector<const Connection*> ReplicasFor(const std::string& route_id) const;

  absl::StatusOr<v1::ModelInfo> GetModelInfo() const;
  // Families of `scans` from the EmbeddingService (T = samples, 0 = the model's
  // default), in order, sent in requests of at most `per_request` scans and within the
  // server's advertised limits (ModelInfo.max_scans_per_request, max_message_bytes).
  absl::StatusOr<std::vector<v1::Embedding>> Embed(const std::vector<v1::Scan>& scans,
                                                   uint32_t samples = 0,
                                                   int per_request = 8) const;

  // One query; request.route_id picks the shard. `request_bytes`/`response_bytes`,
  // when given, receive the serialised sizes.
  absl::StatusOr<v1::LocalizeResponse> LocalizeScan(const v1::LocalizeRequest& request,
                                                    size_t* request_bytes = nullptr,
                                                    size_t* response_bytes = nullptr) const;

  // A streaming session to one of the route's replicas (round-robin, skipping those
  // whose channel is failing to connect), see localize_session.h.
  std::unique_ptr<LocalizeSession> OpenLocalizeSession(const std::string& route_id, int window,
                                                       uint32_t top_k = 5,
                                                       uint32_t samples = 0) const;

  // Streams `header` then every place of `source` to each of the route's shards in
  // turn. A route changes only if its whole stream succeeds; retried from the start
  // on UNAVAILABLE. A replica that fails is named in the error, with those that took it.
  absl::StatusOr<v1::UploadTeachRunResponse> UploadTeachRun(
      const v1::TeachRunHeader& header, TeachPlaceSource& source,
      const UploadProgressFn& progress = nullptr) const;

  // Routes from every shard; shards that fail are listed in `failures`.
  RouteListing ListRoutes() const;
  absl::StatusOr<v1::RouteInfo> GetRoute(const std::string& route_id) const;
  // Deletes from every replica; true if any held the route.
  absl::StatusOr<bool> DeleteRoute(const std::string& route_id) const;

 private:
  RadarplaceClient(ShardMap shard_map, std::vector<std::unique_ptr<Connection>> shards,
                   std::unique_ptr<Connection> embedding);
  // Runs `attempt` on the route's replicas: one try each from a rotating start,
  // rounds separated by the retry backoff, until an answer that is not UNAVAILABLE.
  // `*served_by` receives the target of the last try.
  grpc::Status CallReplicas(
      const std::string& route_id,
      const std::function<grpc::Status(const Connection&, grpc::ClientContext*)>& attempt,
      std::string* served_by) const;
  grpc::Status UploadAttempt(grpc::ClientContext* context, const Connection& shard,
                             const v1::TeachRunHeader& header, TeachPlaceSource& source,
                             const UploadProgressFn& progress, int attempt,
                             v1::UploadTeachRunResponse* response,
                             absl::Status* source_error) const;

  // The embedding server's request limits, read once by the first Embed and re-read
  // after a call the server refuses for its size (a restarted server may differ).
  struct EmbedLimits {
    size_t scans_per_request = 0;  // 0: not advertised
    size_t message_bytes = 0;
  };
  absl::StatusOr<EmbedLimits> CachedEmbedLimits() const;
  void ForgetEmbedLimits() const;

  ShardMap shard_map_;
  std::vector<std::unique_ptr<Connection>> shards_;  // parallel to shard_map_.shards()
  std::unique_ptr<Connection> embedding_;
  mutable std::atomic<uint64_t> next_replica_{0};
  mutable std::mutex limits_mu_;
  mutable std::optional<EmbedLimits> embed_limits_;  // guarded by limits_mu_
};

}  // namespace radarplace::client
