// gRPC MapService: teach-run uploads, localization (unary and streaming) and route
// management over a RouteStore, embedding raw scans through an EmbeddingSource.
//
// Thread-safe (gRPC calls the handlers concurrently; state lives in the store).
#pragma once

#include <grpcpp/grpcpp.h>

#include "absl/status/statusor.h"
#include "radarplace/v1/map.grpc.pb.h"
#include <memory>
#include <vector>

#include "server/route_sequence.h"
#include "server/stream_odometry.h"
#include "server/service_context.h"

namespace radarplace::server {

class MapServiceImpl final : public v1::MapService::Service {
 public:
  explicit MapServiceImpl(const ServiceContext* context);

  grpc::Status UploadTeachRun(grpc::ServerContext* context,
                              grpc::ServerReader<v1::UploadTeachRunRequest>* reader,
                              v1::UploadTeachRunResponse* response) override;
  grpc::Status LocalizeScan(grpc::ServerContext* context, const v1::LocalizeRequest* request,
                            v1::LocalizeResponse* response) override;
  grpc::Status LocalizeStream(
      grpc::ServerContext* context,
      grpc::ServerReaderWriter<v1::LocalizeResponse, v1::LocalizeRequest>* stream) override;
  grpc::Status ListRoutes(grpc::ServerContext* context, const v1::ListRoutesRequest* request,
                          v1::ListRoutesResponse* response) override;
  grpc::Status GetRoute(grpc::ServerContext* context, const v1::GetRouteRequest* request,
                        v1::RouteInfo* response) override;
  grpc::Status DeleteRoute(grpc::ServerContext* context, const v1::DeleteRouteRequest* request,
                           v1::DeleteRouteResponse* response) override;

 private:
  // Validation, embedding and search for one request; `field` prefixes error messages.
  // `route` and `views` (may be null) receive the snapshot searched and the query's
  // families, as driven first.
  absl::StatusOr<v1::LocalizeResponse> Localize(
      const v1::LocalizeRequest& request, absl::Time deadline, const std::string& field,
      std::shared_ptr<const RouteSnapshot>* route = nullptr,
      std::vector<v1::Embedding>* views = nullptr) const;
  grpc::Status Admit(const grpc::ServerContext& context, Role role, const char* what) const;

  const ServiceContext* ctx_;
  // Per route version, what streams' sequence filters share (built on first use).
  std::unique_ptr<RouteSequences> sequences_;
  std::unique_ptr<ScanDecoders> odometry_decoders_;  // radar odometry of streams
};

}  // namespace radarplace::server
