#include "server/server.h"

#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>
#include <grpcpp/security/server_credentials.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>

#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/strip.h"
#include "absl/synchronization/notification.h"
#include "lib/model/default_model.h"
#include "lib/model/embedder.h"
#include "server/embedding_core.h"
#include "server/embedding_service.h"
#include "server/embedding_source.h"
#include "server/map_service.h"
#include "server/metrics.h"
#include "server/route_store.h"
#include "server/service_context.h"
#include "spdlog/spdlog.h"

namespace radarplace::server {

namespace {

constexpr char kEmbeddingServiceName[] = "radarplace.v1.EmbeddingService";
constexpr char kMapServiceName[] = "radarplace.v1.MapService";

// The host part of "host:port", "[v6]:port" or "v6-without-port".
std::string HostOf(const std::string& address) {
  if (!address.empty() && address[0] == '[') {
    size_t close = address.find(']');
    return close == std::string::npos ? address : address.substr(1, close - 1);
  }
  size_t colon = address.rfind(':');
  if (colon == std::string::npos || address.find(':') != colon) {
    return colon == std::string::npos ? address : address.substr(0, colon);
  }
  return address.substr(0, colon);
}

bool IsLoopback(const std::string& host) {
  return host == "localhost" || host == "::1" || absl::StartsWith(host, "127.");
}

absl::StatusOr<std::string> ReadText(const std::string& path, const char* flag) {
  std::ifstream in(path);
  if (!in) return absl::NotFoundError(absl::StrCat(flag, " ", path, ": cannot open"));
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

absl::Status CheckOptions(const ServerOptions& o) {
  if (!o.embedding_service && !o.map_service) {
    return absl::InvalidArgumentError("--services: enable embedding, map or both");
  }
  if (o.tls_cert_file.empty() != o.tls_key_file.empty()) {
    return absl::InvalidArgumentError("--tls-cert and --tls-key: give both or neither");
  }
  if (!o.tls_client_ca_file.empty() && o.tls_cert_file.empty()) {
    return absl::InvalidArgumentError("--tls-client-ca: needs --tls-cert and --tls-key");
  }
  if (!o.cert_roles_file.empty() && o.tls_client_ca_file.empty()) {
    return absl::InvalidArgumentError("--cert-roles: needs --tls-client-ca to verify certificates");
  }
  if (o.map_service && o.data_dir.empty()) {
    return absl::InvalidArgumentError("--data-dir: required for the map service");
  }
  bool needs_model = o.embedding_service || (o.map_service && o.embedding_target.empty());
  if (needs_model && !o.embedder && o.model_dir.empty()) {
    return absl::InvalidArgumentError(
        "--model-dir: required (the embedding service, or a map service without "
        "--embedding-target, runs the model here)");
  }
  if (!(o.stream_accept_confidence >= 0 && o.stream_accept_confidence <= 1)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "--stream-accept-confidence: expected 0..1, got ", o.stream_accept_confidence));
  }
  if (o.localize_candidates < 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("--localize-candidates: expected >= 1, got ", o.localize_candidates));
  }
  if (o.batching.max_batch < 1 || o.batching.max_queue < 1 || o.batching.workers < 1 ||
      o.batching.max_queue_delay_us < 0) {
    return absl::InvalidArgumentError(
        "--max-batch, --max-queue, --embed-workers >= 1 and --max-queue-delay-us >= 0 expected");
  }
  if (o.max_message_bytes < (1 << 20)) {
    return absl::InvalidArgumentError(
        absl::StrCat("--max-message-bytes: at least 1 MiB, got ", o.max_message_bytes));
  }
  if (o.max_scans_per_request < 1) {
    return absl::InvalidArgumentError("--max-scans-per-request: expected >= 1");
  }
  if (o.default_thresholds.max_kl < 0 || o.default_thresholds.max_uncertainty < 0) {
    return absl::InvalidArgumentError("--max-kl / --max-uncertainty: expected >= 0");
  }
  return absl::OkStatus();
}

class ServerImpl : public Server {
 public:
  int port() const override { return port_; }
  std::string target() const override {
    std::string host = HostOf(options_address_);
    if (host.empty() || host == "0.0.0.0" || host == "::" || host == "[::]") host = "127.0.0.1";
    if (host.find(':') != std::string::npos) host = absl::StrCat("[", host, "]");
    return absl::StrCat(host, ":", port_);
  }
  int metrics_port() const override { return metrics_ ? metrics_->exposer_port() : 0; }

  void Shutdown(absl::Duration grace) override {
    std::call_once(shutdown_once_, [&] {
      if (!grpc_server_) {
        stopped_.Notify();
        return;
      }
      spdlog::info("server: shutting down (grace {}); refusing new calls",
                   absl::FormatDuration(grace));
      if (auto* health = grpc_server_->GetHealthCheckService()) health->Shutdown();
      if (metrics_) metrics_->SetServing(false);  // as health: NOT_SERVING from here on
      grpc_server_->Shutdown(absl::ToChronoTime(absl::Now() + grace));
      grpc_server_->Wait();
      // Services are gone; now the backends may go (batcher joins its workers).
      routes_.reset();
      embedding_source_.reset();
      embedding_.reset();
      spdlog::info("server: stopped");
      stopped_.Notify();
    });
  }
  void Wait() override { stopped_.WaitForNotification(); }
  ~ServerImpl() override { Shutdown(absl::Seconds(1)); }

  // Written by StartServer before the server is returned; read-only afterwards.

  std::string options_address_;
  int port_ = 0;
  std::unique_ptr<ServerMetrics> metrics_;
  std::unique_ptr<ServiceContext> context_;
  std::unique_ptr<EmbeddingCore> embedding_;
  std::unique_ptr<EmbeddingSource> embedding_source_;
  std::unique_ptr<RouteStore> routes_;
  std::unique_ptr<EmbeddingServiceImpl> embedding_service_;
  std::unique_ptr<MapServiceImpl> map_service_;
  std::unique_ptr<grpc::Server> grpc_server_;
  std::once_flag shutdown_once_;
  absl::Notification stopped_;
};

}  // namespace

absl::StatusOr<std::unique_ptr<Server>> StartServer(ServerOptions options) {
  if (absl::Status s = CheckOptions(options); !s.ok()) return s;
  auto server = std::make_unique<ServerImpl>();
  server->options_address_ = options.listen_address;
  server->metrics_ = std::make_unique<ServerMetrics>();
  server->context_ = std::make_unique<ServiceContext>();
  ServiceContext& ctx = *server->context_;
  ctx.metrics = server->metrics_.get();

  // --- security ---
  const std::string host = HostOf(options.listen_address);
  const bool loopback = IsLoopback(host);
  const bool tls = !options.tls_cert_file.empty();
  if (!tls && !loopback && !options.allow_plaintext) {
    return absl::FailedPreconditionError(absl::StrCat(
        "--listen ", options.listen_address,
        ": plaintext on a non-loopback address needs --allow-plaintext (or --tls-cert/--tls-key)"));
  }
  if (!options.tokens_file.empty()) {
    auto tokens = TokenTable::Load(options.tokens_file);
    if (!tokens.ok()) return tokens.status();
    ctx.tokens = std::move(*tokens);
    spdlog::info("auth: {} bearer tokens from {}", ctx.tokens.size(), options.tokens_file);
  }
  if (!options.cert_roles_file.empty()) {
    if (absl::Status s = ctx.tokens.LoadCertificateRoles(options.cert_roles_file); !s.ok()) return s;
    spdlog::info("auth: {} certificate identities from {}", ctx.tokens.certificate_identities(),
                 options.cert_roles_file);
  }
  if (!ctx.tokens.enabled()) {  // no tokens or certificate roles: calls are not authenticated
    if (!tls && !loopback) {
      return absl::FailedPreconditionError(absl::StrCat(
          "--listen ", options.listen_address,
          ": plaintext without --tokens-file is allowed only on a loopback address"));
    }
    spdlog::warn("auth: no --tokens-file: every caller may embed, localize, upload and delete ({})",
                 loopback ? "loopback only" : "TLS, non-loopback");
  }
  std::shared_ptr<grpc::ServerCredentials> credentials;
  if (tls) {
    auto cert = ReadText(options.tls_cert_file, "--tls-cert");
    if (!cert.ok()) return cert.status();
    auto key = ReadText(options.tls_key_file, "--tls-key");
    if (!key.ok()) return key.status();
    grpc::SslServerCredentialsOptions ssl;
    ssl.pem_key_cert_pairs.push_back({*key, *cert});
    if (!options.tls_client_ca_file.empty()) {
      auto ca = ReadText(options.tls_client_ca_file, "--tls-client-ca");
      if (!ca.ok()) return ca.status();
      // Requested and verified when presented; token-only clients still connect.
      ssl.pem_root_certs = *ca;
      ssl.client_certificate_request = GRPC_SSL_REQUEST_CLIENT_CERTIFICATE_AND_VERIFY;
      spdlog::info("tls: client certificates verified against {}", options.tls_client_ca_file);
    }
    credentials = grpc::SslServerCredentials(ssl);
    spdlog::info("tls: serving with certificate {}", options.tls_cert_file);
  } else {
    credentials = grpc::InsecureServerCredentials();
    spdlog::warn("tls: plaintext on {}{}", options.listen_address,
                 loopback ? " (loopback)" : " (tokens travel unencrypted)");
  }

  if (!options.metrics_address.empty()) {
    if (absl::Status s = server->metrics_->StartExposer(options.metrics_address); !s.ok()) return s;
    spdlog::info("metrics: /metrics on port {}", server->metrics_->exposer_port());
  }

  // --- bind first, so health answers NOT_SERVING while the model and routes load ---
  ctx.options = options;
  server->embedding_service_ = std::make_unique<EmbeddingServiceImpl>(&ctx);
  server->map_service_ = std::make_unique<MapServiceImpl>(&ctx);
  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  grpc::ServerBuilder builder;
  builder.AddListeningPort(options.listen_address, credentials, &server->port_);
  builder.SetMaxReceiveMessageSize(options.max_message_bytes);
  builder.SetMaxSendMessageSize(options.max_message_bytes);
  if (options.threads > 0) {
    grpc::ResourceQuota quota("radarplace-server");
    quota.SetMaxThreads(options.threads);
    builder.SetResourceQuota(quota);
  }
  if (options.embedding_service) builder.RegisterService(server->embedding_service_.get());
  if (options.map_service) builder.RegisterService(server->map_service_.get());
  server->grpc_server_ = builder.BuildAndStart();
  if (!server->grpc_server_ || server->port_ == 0) {
    return absl::UnavailableError(
        absl::StrCat("--listen ", options.listen_address, ": cannot bind"));
  }
  auto* health = server->grpc_server_->GetHealthCheckService();
  health->SetServingStatus(false);
  health->SetServingStatus(kEmbeddingServiceName, false);
  health->SetServingStatus(kMapServiceName, false);
  spdlog::info("server: listening on {} (port {}), services:{}{}", options.listen_address,
               server->port_, options.embedding_service ? " embedding" : "",
               options.map_service ? " map" : "");

  // --- load ---
  std::shared_ptr<model::Embedder> embedder = options.embedder;
  const bool needs_model =
      options.embedding_service || (options.map_service && options.embedding_target.empty());
  if (needs_model && !embedder) {
    model::RuntimeOptions runtime;
    runtime.device = options.device;
    runtime.threads = options.torch_threads;
    auto loaded = model::LoadEmbedder(options.model_dir, runtime);
    if (!loaded.ok()) return loaded.status();  // ~ServerImpl stops the gRPC server
    embedder = std::move(*loaded);
  }
  if (embedder) {
    server->embedding_ = std::make_unique<EmbeddingCore>(
        embedder, options.batching, options.max_scans_per_request, server->metrics_.get(),
        options.max_message_bytes);
    ctx.embedding = server->embedding_.get();
    const auto& info = embedder->info();
    spdlog::info("model: {} ({}, W={} at {} m/px, d={}, families {}, T={}), batching max {} "
                 "images / {} us",
                 info.model_id, info.backbone, info.width, info.metres_per_pixel, info.dim,
                 info.families, info.default_samples, options.batching.max_batch,
                 options.batching.max_queue_delay_us);
  }
  if (options.map_service) {
    if (!options.embedding_target.empty()) {
      RemoteEmbeddingOptions remote;
      remote.target = options.embedding_target;
      remote.bearer_token = options.embedding_target_token;
      remote.ca_file = options.embedding_target_ca;
      remote.max_message_bytes = options.max_message_bytes;
      auto source = MakeRemoteEmbeddingSource(remote);
      if (!source.ok()) return source.status();
      server->embedding_source_ = std::move(*source);
      spdlog::info("map: embedding raw scans via {}", options.embedding_target);
    } else {
      server->embedding_source_ = MakeLocalEmbeddingSource(server->embedding_.get());
    }
    ctx.embedding_source = server->embedding_source_.get();
    RouteStoreOptions store_options;
    store_options.calibration.exclusion_us = options.calibration_exclusion_us;
    store_options.calibration.rank_by = options.rank_by;
    store_options.calibration.scan_context = options.scan_context_rerank;
    store_options.index = options.route_index;
    if (options.compact_families) {
      std::string path = options.projection_file;
      if (path.empty()) {
        path = (std::filesystem::path(options.model_dir.empty() ? model::DefaultModelDir()
                                                                 : options.model_dir) /
                place::FamilyProjection::kFileName)
                   .string();
      }
      auto projection = place::FamilyProjection::Load(path);
      if (!projection.ok()) {
        return absl::Status(projection.status().code(),
                            absl::StrCat("--compact-families: ", projection.status().message(),
                                         " (fit one with `radarplace fit-projection`)"));
      }
      spdlog::info("map: new routes store compact families ({} → {} dims, model {}, {:.1f}% of "
                   "the variance kept)", projection->in_dim(), projection->out_dim(),
                   projection->model_id(), 100 * projection->explained_variance());
      store_options.index.projection =
          std::make_shared<const place::FamilyProjection>(std::move(*projection));
    }
    auto store = RouteStore::Open(options.data_dir, store_options, server->metrics_.get());
    if (!store.ok()) return store.status();
    server->routes_ = std::move(*store);
    ctx.routes = server->routes_.get();
    spdlog::info("map: {} routes, {} places from {}", server->routes_->num_routes(),
                 server->routes_->num_places(), options.data_dir);
  }
  ctx.ready.store(true, std::memory_order_release);
  server->metrics_->SetServing(true);
  health->SetServingStatus(true);
  if (options.embedding_service) health->SetServingStatus(kEmbeddingServiceName, true);
  if (options.map_service) health->SetServingStatus(kMapServiceName, true);
  spdlog::info("server: SERVING");
  return std::unique_ptr<Server>(std::move(server));
}

}  // namespace radarplace::server
