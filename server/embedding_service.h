// gRPC EmbeddingService over an EmbeddingCore: authentication, deadlines, metrics.
//
// Thread-safe (gRPC calls the handlers concurrently).
#pragma once

#include <grpcpp/grpcpp.h>

#include "radarplace/v1/embedding.grpc.pb.h"
#include "server/service_context.h"

namespace radarplace::server {

class EmbeddingServiceImpl final : public v1::EmbeddingService::Service {
 public:
  explicit EmbeddingServiceImpl(const ServiceContext* context) : ctx_(context) {}

  grpc::Status Embed(grpc::ServerContext* context, const v1::EmbedRequest* request,
                     v1::EmbedResponse* response) override;
  grpc::Status GetModelInfo(grpc::ServerContext* context, const v1::GetModelInfoRequest* request,
                            v1::ModelInfo* response) override;

 private:
  const ServiceContext* ctx_;
};

}  // namespace radarplace::server
