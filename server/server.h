// The radarplace gRPC server as a library: start EmbeddingService and/or MapService
// in this process, on a port of your choosing (0 = let the OS pick), stop it again.
//
// radarplace-server (server/main.cc) is a thin flag parser around StartServer; tests
// and tools start the same server in-process with an injected model.
//
// Thread-safety: Server's methods may be called from any thread; Shutdown() is
// idempotent and also runs from the destructor.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "absl/time/time.h"
#include "lib/place/route_index.h"
#include "server/route_index_policy.h"
#include "server/scan_context_descriptor.h"

namespace radarplace::model {
class Embedder;
}

namespace radarplace::server {

// Dynamic batching of Embed work (one network call for many concurrent requests).
struct BatchingOptions {
  int max_batch = 16;              // images per network call; 1 disables batching
  int64_t max_queue_delay_us = 2000;  // how long the first queued image waits for company
  int max_queue = 512;             // images waiting beyond this → RESOURCE_EXHAUSTED
  int workers = 1;                 // threads that run the network (never gRPC's threads)
};

// Where a localization is trusted unless the route carries its own (calibrated) values.
// 0 = no limit. See docs/services.md for the rule.
struct DefaultThresholds {
  double max_kl = 0.0;
  double max_uncertainty = 0.0;
};

struct ServerOptions {
  // host:port to listen on; port 0 lets the OS pick (read it back with Server::port()).
  std::string listen_address = "127.0.0.1:0";
  bool embedding_service = true;
  bool map_service = true;

  // The model: an injected embedder (tests, tools) wins over model_dir (LoadEmbedder).
  // Needed when embedding_service is on, or when map_service runs without
  // embedding_target.
  std::shared_ptr<model::Embedder> embedder;
  std::string model_dir;
  std::string device = "cpu";  // libtorch device for model_dir
  int torch_threads = 0;       // intra-op threads per network call; 0 = all cores

  // Map-only servers embed raw scans through this remote EmbeddingService (host:port).
  // Empty: in-process (requires the model here). TLS to it when embedding_target_ca is set.
  std::string embedding_target;
  std::string embedding_target_token;  // bearer token presented to it, if it checks tokens
  std::string embedding_target_ca;     // PEM root certificate file for TLS to it

  // Routes live here (one directory per route); required for map_service.
  std::string data_dir;
  // FAISS candidates over the means that are then ordered by `rank_by`.
  int localize_candidates = 50;
  // How candidates are ordered: KL(query ‖ place), the paper's distributional
  // similarity, or the means' cosine distance (FAISS's own order). Acceptance and
  // calibration use the best candidate of this order either way.
  place::Rerank rank_by = place::Rerank::kKl;
  // On by default: 10 places, weight 8 (docs/services.md has how they were chosen).
  ScanContextRerank scan_context_rerank{10, 8};
  DefaultThresholds default_thresholds;
  // Streams: a sequence filter per stream (docs/sequence.md) gives each response an
  // estimate, and `accepted` means tracking with at least this confidence. false:
  // streams answer scan by scan, as LocalizeScan does.
  bool stream_sequence = true;
  // Streams whose messages carry no odometry get radar odometry from consecutive scans.
  bool stream_radar_odometry = true;
  double stream_accept_confidence = 0.9;
  // Which structure each route searches with and whether new routes store compact
  // families (docs/scaling.md). The projection for compact families is read from
  // projection_file, or <model_dir>/projection.bin when that is empty.
  RouteIndexPolicy route_index;
  bool compact_families = false;
  std::string projection_file;
  // A calibrated route ignores places closer than this in time to the held-out place.
  int64_t calibration_exclusion_us = 10'000'000;

  // gRPC request-handling threads (sync server); 0 = gRPC's default.
  int threads = 0;
  BatchingOptions batching;
  // Largest request or response, bytes (a real Oxford polar scan is ~1.5 MB).
  int max_message_bytes = 8 << 20;
  // Scans per EmbedRequest.
  int max_scans_per_request = 64;

  // TLS: both or neither. PEM files.
  std::string tls_cert_file;
  std::string tls_key_file;
  // Plaintext (no TLS) on a non-loopback address is refused unless this is set, even
  // with tokens: they would travel unencrypted. For deployments whose network already
  // encrypts (a service mesh, a TLS-terminating proxy).
  bool allow_plaintext = false;
  // Bearer tokens with roles, one "<token> <role> [name]" per line, '#' comments.
  // Roles: vehicle (embed, localize, read routes), operator (also upload, delete).
  // Empty: no authentication, allowed only on a loopback listen address.
  std::string tokens_file;
  // Mutual TLS (with tls_cert_file): clients may present a certificate signed by this CA
  // (PEM); cert_roles_file maps verified certificates' common names to roles
  // ("<common name> <role>" per line). Calls without a listed certificate fall back to
  // their bearer token.
  std::string tls_client_ca_file;
  std::string cert_roles_file;

  // host:port for the Prometheus /metrics endpoint; empty = none. Port 0 = OS picks.
  std::string metrics_address;
};

class Server {
 public:
  virtual ~Server() = default;
  // The port gRPC is listening on.
  virtual int port() const = 0;
  // "host:port" a client on this machine can dial (loopback for wildcard addresses).
  virtual std::string target() const = 0;
  // The /metrics port, 0 without a metrics endpoint.
  virtual int metrics_port() const = 0;
  // Stops accepting calls; in-flight calls get up to `grace` to finish, then are
  // cancelled. Blocks until the server has stopped.
  virtual void Shutdown(absl::Duration grace = absl::Seconds(5)) = 0;
  // Blocks until Shutdown() has completed (from another thread or a signal handler).
  virtual void Wait() = 0;
};

// Loads the model (unless injected) and the routes under data_dir, then serves.
// Health (grpc.health.v1) reports SERVING only once both are loaded. Errors: bad
// options (named), unreadable model or routes, a port that cannot be bound, plaintext
// without tokens on a non-loopback address.
absl::StatusOr<std::unique_ptr<Server>> StartServer(ServerOptions options);

}  // namespace radarplace::server
