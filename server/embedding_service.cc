#include "server/embedding_service.h"

#include "server/embedding_core.h"
#include "server/grpc_status.h"
#include "server/metrics.h"

namespace radarplace::server {

namespace {
const grpc::Status kLoading(grpc::StatusCode::UNAVAILABLE, "server is still loading the model");
}

grpc::Status EmbeddingServiceImpl::Embed(grpc::ServerContext* context,
                                         const v1::EmbedRequest* request,
                                         v1::EmbedResponse* response) {
  CallRecorder recorder(ctx_->metrics, "EmbeddingService/Embed");
  if (grpc::Status s = ctx_->tokens.Check(*context, Role::kVehicle, "Embed"); !s.ok()) {
    return recorder.Done(s);
  }
  if (!ctx_->is_ready()) return recorder.Done(kLoading);
  auto result = ctx_->embedding->Embed(*request, CallDeadline(*context));
  if (!result.ok()) return recorder.Done(ToGrpcStatus(result.status()));
  *response = std::move(*result);
  return recorder.Done(grpc::Status::OK);
}

grpc::Status EmbeddingServiceImpl::GetModelInfo(grpc::ServerContext* context,
                                                const v1::GetModelInfoRequest* request,
                                                v1::ModelInfo* response) {
  CallRecorder recorder(ctx_->metrics, "EmbeddingService/GetModelInfo");
  if (grpc::Status s = ctx_->tokens.Check(*context, Role::kVehicle, "GetModelInfo"); !s.ok()) {
    return recorder.Done(s);
  }
  if (!ctx_->is_ready()) return recorder.Done(kLoading);
  *response = ctx_->embedding->info();
  return recorder.Done(grpc::Status::OK);
}

}  // namespace radarplace::server
