#include "client/connection.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <random>
#include <sstream>
#include <thread>

#include "absl/strings/str_cat.h"
#include "grpcpp/create_channel.h"
#include "grpcpp/security/credentials.h"
#include "grpcpp/support/channel_arguments.h"

namespace radarplace::client {

absl::StatusOr<std::string> ReadSmallFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::NotFoundError(absl::StrCat(path, ": cannot open for reading"));
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) return absl::DataLossError(absl::StrCat(path, ": read failed"));
  return text.str();
}

absl::Status FromGrpc(const grpc::Status& status, const std::string& context) {
  if (status.ok()) return absl::OkStatus();
  // gRPC and absl share the canonical code numbering.
  return absl::Status(static_cast<absl::StatusCode>(status.error_code()),
                      absl::StrCat(context, ": ", status.error_message()));
}

namespace {
std::shared_ptr<grpc::Channel> MakeChannel(const std::string& target,
                                           const ConnectionOptions& options) {
  grpc::ChannelArguments args;
  // gRPC's own reconnect backoff starts at 1 s and grows to 120 s; a vehicle whose
  // server restarts must reconnect within our retry window, so keep it short.
  args.SetInt(GRPC_ARG_INITIAL_RECONNECT_BACKOFF_MS, 100);
  args.SetInt(GRPC_ARG_MIN_RECONNECT_BACKOFF_MS, 100);
  args.SetInt(GRPC_ARG_MAX_RECONNECT_BACKOFF_MS, 1000);
  // Polar scans are ~1.5 MB; leave room for several per message.
  args.SetMaxReceiveMessageSize(64 << 20);
  args.SetMaxSendMessageSize(64 << 20);
  // Several targets behind one DNS name (a headless Service) are balanced per call.
  args.SetLoadBalancingPolicyName("round_robin");
  std::shared_ptr<grpc::ChannelCredentials> credentials;
  if (options.tls_root_cert_pem.empty()) {
    credentials = grpc::InsecureChannelCredentials();
  } else {
    grpc::SslCredentialsOptions ssl;
    ssl.pem_root_certs = options.tls_root_cert_pem;
    ssl.pem_cert_chain = options.tls_client_cert_pem;
    ssl.pem_private_key = options.tls_client_key_pem;
    credentials = grpc::SslCredentials(ssl);
  }
  return grpc::CreateCustomChannel(target, credentials, args);
}
}  // namespace

Connection::Connection(std::string target, ConnectionOptions options)
    : target_(std::move(target)), options_(std::move(options)),
      channel_(MakeChannel(target_, options_)) {}

void Connection::Prepare(grpc::ClientContext* context, double deadline_s) const {
  if (!options_.token.empty()) context->AddMetadata("authorization", "Bearer " + options_.token);
  if (deadline_s > 0) {
    context->set_deadline(std::chrono::system_clock::now() +
                          std::chrono::microseconds(static_cast<int64_t>(deadline_s * 1e6)));
  }
}

double Connection::BackoffSeconds(const RetryPolicy& policy, int attempt) {
  if (attempt <= 1) return 0.0;
  const double raw = policy.initial_backoff_s * std::pow(policy.multiplier, attempt - 2);
  return std::min(raw, policy.max_backoff_s);
}

grpc::Status Connection::CallWithRetries(
    const std::function<grpc::Status(grpc::ClientContext*)>& attempt) const {
  return CallWithRetries(attempt, options_.deadline_s);
}

grpc::Status Connection::CallWithRetries(
    const std::function<grpc::Status(grpc::ClientContext*)>& attempt, double deadline_s) const {
  thread_local std::mt19937_64 rng(std::random_device{}());
  const int attempts = std::max(1, options_.retry.max_attempts);
  grpc::Status status;
  for (int n = 1; n <= attempts; ++n) {
    if (n > 1) {
      std::uniform_real_distribution<double> jitter(1.0 - options_.retry.jitter,
                                                    1.0 + options_.retry.jitter);
      const double sleep_s = BackoffSeconds(options_.retry, n) * jitter(rng);
      std::this_thread::sleep_for(std::chrono::microseconds(static_cast<int64_t>(sleep_s * 1e6)));
    }
    grpc::ClientContext context;
    Prepare(&context, deadline_s);
    status = attempt(&context);
    if (status.error_code() != grpc::StatusCode::UNAVAILABLE) return status;
  }
  if (attempts > 1) {
    return grpc::Status(status.error_code(),
                        absl::StrCat(status.error_message(), " (after ", attempts, " attempts)"));
  }
  return status;
}

}  // namespace radarplace::client
