// What the gRPC service implementations share: the loaded backends, the token table,
// metrics and options. The server binds its port before the model and the routes are
// loaded (so health can answer NOT_SERVING meanwhile); handlers answer UNAVAILABLE
// until ready() turns true, after which the pointers below never change.
//
// Thread-safe: ready() is an acquire load; everything it guards is immutable after.
#pragma once

#include <atomic>
#include <chrono>
#include <memory>

#include <grpcpp/server_context.h>

#include "absl/time/time.h"
#include "server/auth.h"
#include "server/server.h"

namespace radarplace::server {

class EmbeddingCore;
class EmbeddingSource;
class RouteStore;
class ServerMetrics;

struct ServiceContext {
  ServerOptions options;
  TokenTable tokens;
  ServerMetrics* metrics = nullptr;
  // Set before `ready`; null when the corresponding service is off.
  EmbeddingCore* embedding = nullptr;           // in-process model
  EmbeddingSource* embedding_source = nullptr;  // what MapService embeds with (may be remote)
  RouteStore* routes = nullptr;
  std::atomic<bool> ready{false};

  bool is_ready() const { return ready.load(std::memory_order_acquire); }
};

// The call's deadline as absl::Time (InfiniteFuture when the client set none).
inline absl::Time CallDeadline(const grpc::ServerContext& context) {
  auto deadline = context.deadline();
  if (deadline >= std::chrono::system_clock::time_point::max() - std::chrono::hours(24 * 365)) {
    return absl::InfiniteFuture();
  }
  return absl::FromChrono(deadline);
}

}  // namespace radarplace::server
