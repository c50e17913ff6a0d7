#include "client/radarplace_client.h"

#include <algorithm>
#include <future>

#include "absl/strings/str_cat.h"
#include "radarplace/v1/embedding.grpc.pb.h"
#include "radarplace/v1/map.grpc.pb.h"

namespace radarplace::client {

absl::StatusOr<std::unique_ptr<RadarplaceClient>> RadarplaceClient::Create(
    const ClientOptions& options) {
  absl::StatusOr<ShardMap> map =
      options.placement_path.empty()
          ? ShardMap::Create(options.map_targets)
          : ShardMap::CreateWithPlacement(options.map_targets, options.placement_path);
  if (!map.ok()) return map.status();
  std::vector<std::unique_ptr<Connection>> shards;
  for (const auto& target : map->shards()) {
    shards.push_back(std::make_unique<Connection>(target, options.connection));
  }
  const std::string embedding_target =
      options.embedding_target.empty() ? map->shards().front() : options.embedding_target;
  auto embedding = std::make_unique<Connection>(embedding_target, options.connection);
  return std::unique_ptr<RadarplaceClient>(
      new RadarplaceClient(std::move(*map), std::move(shards), std::move(embedding)));
}

RadarplaceClient::RadarplaceClient(ShardMap shard_map,
                                   std::vector<std::unique_ptr<Connection>> shards,
                                   std::unique_ptr<Connection> embedding)
    : shard_map_(std::move(shard_map)), shards_(std::move(shards)),
      embedding_(std::move(embedding)) {}

const Connection& RadarplaceClient::ShardFor(const std::string& route_id) const {
  return *shards_[shard_map_.OwnerIndex(route_id)];
}

absl::StatusOr<v1::ModelInfo> RadarplaceClient::GetModelInfo() const {
  auto stub = v1::EmbeddingService::NewStub(embedding_->channel());
  v1::ModelInfo info;
  const grpc::Status status = embedding_->CallWithRetries([&](grpc::ClientContext* context) {
    return stub->GetModelInfo(context, v1::GetModelInfoRequest(), &info);
  });
  if (!status.ok()) return FromGrpc(status, absl::StrCat("GetModelInfo at ", embedding_->target()));
  return info;
}

absl::StatusOr<v1::LocalizeResponse> RadarplaceClient::LocalizeScan(
    const v1::LocalizeRequest& request, size_t* request_bytes, size_t* response_bytes) const {
  const Connection& shard = ShardFor(request.route_id());
  auto stub = v1::MapService::NewStub(shard.channel());
  v1::LocalizeResponse response;
  const grpc::Status status = shard.CallWithRetries([&](grpc::ClientContext* context) {
    response.Clear();
    return stub->LocalizeScan(context, request, &response);
  });
  if (!status.ok()) {
    return FromGrpc(status, absl::StrCat("LocalizeScan route '", request.route_id(), "' at ",
                                         shard.target()));
  }
  if (request_bytes) *request_bytes = request.ByteSizeLong();
  if (response_bytes) *response_bytes = response.ByteSizeLong();
  return response;
}

std::unique_ptr<LocalizeSession> RadarplaceClient::OpenLocalizeSession(const std::string& route_id,
                                                                       int window, uint32_t top_k,
                                                                       uint32_t samples) const {
  return std::make_unique<LocalizeSession>(ShardFor(route_id), route_id, window, top_k, samples);
}

grpc::Status RadarplaceClient::UploadAttempt(grpc::ClientContext* context, const Connection& shard,
                                             const v1::TeachRunHeader& header,
                                             TeachPlaceSource& source,
                                             const UploadProgressFn& progress, int attempt,
                                             v1::UploadTeachRunResponse* response,
                                             absl::Status* source_error) const {
  auto stub = v1::MapService::NewStub(shard.channel());
  auto writer = stub->UploadTeachRun(context, response);
  UploadProgress state;
  state.places_total = source.size();
  state.attempt = attempt;
  v1::UploadTeachRunRequest request;
  *request.mutable_header() = header;
  bool open = writer->Write(request);
  state.bytes_sent += request.ByteSizeLong();
  for (size_t i = 0; open && i < source.size(); ++i) {
    request.Clear();
    absl::Status read = source.Read(i, request.mutable_place());
    if (!read.ok()) {
      // Abandon the stream: the server discards a cancelled upload.
      *source_error = read;
      context->TryCancel();
      writer->Finish();
      return grpc::Status(grpc::StatusCode::CANCELLED, "upload source failed");
    }
    open = writer->Write(request);
    state.bytes_sent += request.ByteSizeLong();
    state.places_sent = i + 1;
    if (progress) progress(state);
  }
  if (open) writer->WritesDone();
  return writer->Finish();
}

absl::StatusOr<v1::UploadTeachRunResponse> RadarplaceClient::UploadTeachRun(
    const v1::TeachRunHeader& header, TeachPlaceSource& source,
    const UploadProgressFn& progress) const {
  const Connection& shard = ShardFor(header.route_id());
  v1::UploadTeachRunResponse response;
  absl::Status source_error;
  int attempt = 0;
  const grpc::Status status = shard.CallWithRetries(
      [&](grpc::ClientContext* context) {
        ++attempt;
        response.Clear();
        return UploadAttempt(context, shard, header, source, progress, attempt, &response,
                             &source_error);
      },
      shard.options().stream_deadline_s);
  if (!source_error.ok()) return source_error;
  if (!status.ok()) {
    return FromGrpc(status, absl::StrCat("UploadTeachRun route '", header.route_id(), "' at ",
                                         shard.target()));
  }
  return response;
}

RouteListing RadarplaceClient::ListRoutes() const {
  // Ask every shard at once: a slow or dead shard costs one deadline, not N.
  std::vector<std::future<absl::StatusOr<v1::ListRoutesResponse>>> answers;
  for (const auto& shard : shards_) {
    answers.push_back(std::async(std::launch::async,
                                 [&shard]() -> absl::StatusOr<v1::ListRoutesResponse> {
      auto stub = v1::MapService::NewStub(shard->channel());
      v1::ListRoutesResponse response;
      const grpc::Status status = shard->CallWithRetries([&](grpc::ClientContext* context) {
        response.Clear();
        return stub->ListRoutes(context, v1::ListRoutesRequest(), &response);
      });
      if (!status.ok()) return FromGrpc(status, absl::StrCat("ListRoutes at ", shard->target()));
      return response;
    }));
  }
  RouteListing listing;
  for (size_t i = 0; i < answers.size(); ++i) {
    auto answer = answers[i].get();
    if (!answer.ok()) {
      listing.failures.push_back(answer.status());
      continue;
    }
    for (const auto& route : answer->routes()) {
      listing.routes.push_back({shards_[i]->target(), route});
    }
  }
  std::sort(listing.routes.begin(), listing.routes.end(),
            [](const RouteOnShard& a, const RouteOnShard& b) {
              return a.route.route_id() < b.route.route_id();
            });
  return listing;
}

absl::StatusOr<v1::RouteInfo> RadarplaceClient::GetRoute(const std::string& route_id) const {
  const Connection& shard = ShardFor(route_id);
  auto stub = v1::MapService::NewStub(shard.channel());
  v1::GetRouteRequest request;
  request.set_route_id(route_id);
  v1::RouteInfo info;
  const grpc::Status status = shard.CallWithRetries([&](grpc::ClientContext* context) {
    info.Clear();
    return stub->GetRoute(context, request, &info);
  });
  if (!status.ok()) {
    return FromGrpc(status, absl::StrCat("GetRoute '", route_id, "' at ", shard.target()));
  }
  return info;
}

absl::StatusOr<bool> RadarplaceClient::DeleteRoute(const std::string& route_id) const {
  const Connection& shard = ShardFor(route_id);
  auto stub = v1::MapService::NewStub(shard.channel());
  v1::DeleteRouteRequest request;
  request.set_route_id(route_id);
  v1::DeleteRouteResponse response;
  const grpc::Status status = shard.CallWithRetries([&](grpc::ClientContext* context) {
    return stub->DeleteRoute(context, request, &response);
  });
  if (!status.ok()) {
    return FromGrpc(status, absl::StrCat("DeleteRoute '", route_id, "' at ", shard.target()));
  }
  return response.deleted();
}

}  // namespace radarplace::client
