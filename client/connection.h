// One gRPC channel to one radarplace server, with the call policy every client call
// shares: bearer token in the metadata, a deadline per attempt, and retries with
// exponential backoff on UNAVAILABLE only (every other code is the server's answer
// and retrying would not change it).
//
// Thread-safe: a Connection may be used by many threads at once.
#pragma once

#include <functional>
#include <memory>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "grpcpp/channel.h"
#include "grpcpp/client_context.h"
#include "grpcpp/support/status.h"

namespace radarplace::client {

struct RetryPolicy {
  int max_attempts = 5;            // attempts in all, including the first; 1 = no retries
  double initial_backoff_s = 0.1;  // sleep before the second attempt
  double max_backoff_s = 2.0;
  double multiplier = 2.0;
  double jitter = 0.2;             // each sleep is scaled by a uniform factor in [1-j, 1+j]
};

struct ConnectionOptions {
  // PEM root certificates; empty means a plaintext channel (loopback, in-cluster mTLS
  // sidecars). With TLS the server's certificate must chain to these roots.
  std::string tls_root_cert_pem;
  // Mutual TLS: this client's certificate chain and private key (PEM), presented to a
  // server that verifies client certificates (radarplace-server --tls-client-ca). Both
  // or neither; only with tls_root_cert_pem.
  std::string tls_client_cert_pem;
  std::string tls_client_key_pem;
  // Sent as "authorization: Bearer <token>" on every call; empty sends nothing.
  std::string token;
  // Deadline of each unary attempt, seconds; 0 = none.
  double deadline_s = 10.0;
  // Deadline of a whole upload or localize stream, seconds; 0 = none.
  double stream_deadline_s = 0.0;
  RetryPolicy retry;
};

// Reads a whole small file (a PEM certificate, a token); errors name the path.
absl::StatusOr<std::string> ReadSmallFile(const std::string& path);

// grpc::Status → absl::Status with the same code; the message gains `context`
// (e.g. "LocalizeScan route r1 at 127.0.0.1:50051") in front.
absl::Status FromGrpc(const grpc::Status& status, const std::string& context);

class Connection {
 public:
  Connection(std::string target, ConnectionOptions options);

  const std::string& target() const { return target_; }
  const ConnectionOptions& options() const { return options_; }
  const std::shared_ptr<grpc::Channel>& channel() const { return channel_; }

  // Adds the token and, when deadline_s > 0, a deadline deadline_s from now.
  void Prepare(grpc::ClientContext* context, double deadline_s) const;

  // Runs `attempt` with a fresh, prepared context (deadline_s per attempt) until it
  // returns something other than UNAVAILABLE or the policy's attempts are spent.
  grpc::Status CallWithRetries(
      const std::function<grpc::Status(grpc::ClientContext*)>& attempt) const;
  grpc::Status CallWithRetries(const std::function<grpc::Status(grpc::ClientContext*)>& attempt,
                               double deadline_s) const;

  // Sleep before attempt number `attempt` (2, 3, ...), without jitter.
  static double BackoffSeconds(const RetryPolicy& policy, int attempt);

 private:
  std::string target_;
  ConnectionOptions options_;
  std::shared_ptr<grpc::Channel> channel_;
};

}  // namespace radarplace::client
