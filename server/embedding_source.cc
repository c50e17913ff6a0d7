#include "server/embedding_source.h"

#include <fstream>
#include <mutex>
#include <optional>
#include <sstream>

#include <grpcpp/grpcpp.h>

#include "absl/strings/str_cat.h"
#include "radarplace/v1/embedding.grpc.pb.h"
#include "server/embedding_core.h"
#include "server/grpc_status.h"

namespace radarplace::server {

namespace {

class LocalEmbeddingSource : public EmbeddingSource {
 public:
  explicit LocalEmbeddingSource(const EmbeddingCore* core) : core_(core) {}
  absl::StatusOr<v1::ModelInfo> Info() override { return core_->info(); }
  absl::StatusOr<v1::EmbedResponse> Embed(const v1::EmbedRequest& request,
                                          absl::Time deadline) override {
    return core_->Embed(request, deadline);
  }

 private:
  const EmbeddingCore* core_;
};

class RemoteEmbeddingSource : public EmbeddingSource {
 public:
  RemoteEmbeddingSource(std::shared_ptr<grpc::Channel> channel, std::string token)
      : stub_(v1::EmbeddingService::NewStub(channel)), token_(std::move(token)) {}

  absl::StatusOr<v1::ModelInfo> Info() override {
    std::lock_guard<std::mutex> lock(mutex_);
    if (info_) return *info_;
    grpc::ClientContext context;
    Prepare(&context, absl::Now() + absl::Seconds(10));
    v1::ModelInfo info;
    grpc::Status s = stub_->GetModelInfo(&context, v1::GetModelInfoRequest(), &info);
    if (!s.ok()) {
      return absl::UnavailableError(
          absl::StrCat("embedding service GetModelInfo: ", s.error_message()));
    }
    info_ = info;
    return info;
  }

  absl::StatusOr<v1::EmbedResponse> Embed(const v1::EmbedRequest& request,
                                          absl::Time deadline) override {
    grpc::ClientContext context;
    Prepare(&context, deadline);
    v1::EmbedResponse response;
    grpc::Status s = stub_->Embed(&context, request, &response);
    if (!s.ok()) return FromGrpcStatus(s);  // keep the remote code: bad scans stay INVALID_ARGUMENT
    return response;
  }

 private:
  void Prepare(grpc::ClientContext* context, absl::Time deadline) {
    if (deadline != absl::InfiniteFuture()) context->set_deadline(absl::ToChronoTime(deadline));
    if (!token_.empty()) context->AddMetadata("authorization", "Bearer " + token_);
  }

  std::unique_ptr<v1::EmbeddingService::Stub> stub_;
  std::string token_;
  std::mutex mutex_;
  std::optional<v1::ModelInfo> info_;
};

}  // namespace

std::unique_ptr<EmbeddingSource> MakeLocalEmbeddingSource(const EmbeddingCore* core) {
  return std::make_unique<LocalEmbeddingSource>(core);
}

absl::StatusOr<std::unique_ptr<EmbeddingSource>> MakeRemoteEmbeddingSource(
    const RemoteEmbeddingOptions& options) {
  std::shared_ptr<grpc::ChannelCredentials> credentials;
  if (options.ca_file.empty()) {
    credentials = grpc::InsecureChannelCredentials();
  } else {
    std::ifstream in(options.ca_file);
    if (!in) return absl::NotFoundError(absl::StrCat("--embedding-target-ca ", options.ca_file, ": cannot open"));
    std::stringstream pem;
    pem << in.rdbuf();
    grpc::SslCredentialsOptions ssl;
    ssl.pem_root_certs = pem.str();
    credentials = grpc::SslCredentials(ssl);
  }
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(options.max_message_bytes);
  args.SetMaxSendMessageSize(options.max_message_bytes);
  // Embedding replicas sit behind a headless Service: resolve every pod and spread
  // calls over them, instead of pinning all of this shard's calls to one HTTP/2 connection.
  args.SetLoadBalancingPolicyName("round_robin");
  auto channel = grpc::CreateCustomChannel(options.target, credentials, args);
  return std::unique_ptr<EmbeddingSource>(
      std::make_unique<RemoteEmbeddingSource>(channel, options.bearer_token));
}

}  // namespace radarplace::server
