#include "client/radarplace_client.h"

#include <algorithm>
#include <chrono>
#include <future>
#include <map>
#include <random>
#include <thread>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "radarplace/v1/embedding.grpc.pb.h"
#include "radarplace/v1/map.grpc.pb.h"

namespace radarplace::client {

absl::StatusOr<std::unique_ptr<RadarplaceClient>> RadarplaceClient::Create(
    const ClientOptions& options) {
  absl::StatusOr<ShardMap> map =
      options.placement_path.empty()
          ? ShardMap::Create(options.map_targets, options.replication)
          : ShardMap::CreateWithPlacement(options.map_targets, options.placement_path,
                                          options.replication);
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

std::vector<const Connection*> RadarplaceClient::ReplicasFor(const std::string& route_id) const {
  std::vector<const Connection*> out;
  for (size_t i : shard_map_.OwnerIndices(route_id)) out.push_back(shards_[i].get());
  return out;
}

grpc::Status RadarplaceClient::CallReplicas(
    const std::string& route_id,
    const std::function<grpc::Status(const Connection&, grpc::ClientContext*)>& attempt,
    std::string* served_by) const {
  const std::vector<const Connection*> replicas = ReplicasFor(route_id);
  if (replicas.size() == 1) {
    *served_by = replicas[0]->target();
    return replicas[0]->CallWithRetries(
        [&](grpc::ClientContext* context) { return attempt(*replicas[0], context); });
  }
  thread_local std::mt19937_64 rng(std::random_device{}());
  const RetryPolicy& policy = replicas[0]->options().retry;
  const int rounds = std::max(1, policy.max_attempts);
  const size_t start = next_replica_.fetch_add(1) % replicas.size();
  grpc::Status status;
  for (int round = 1; round <= rounds; ++round) {
    if (round > 1) {
      std::uniform_real_distribution<double> jitter(1.0 - policy.jitter, 1.0 + policy.jitter);
      std::this_thread::sleep_for(std::chrono::microseconds(
          static_cast<int64_t>(Connection::BackoffSeconds(policy, round) * jitter(rng) * 1e6)));
    }
    for (size_t k = 0; k < replicas.size(); ++k) {
      const Connection& replica = *replicas[(start + k) % replicas.size()];
      grpc::ClientContext context;
      replica.Prepare(&context, replica.options().deadline_s);
      *served_by = replica.target();
      status = attempt(replica, &context);
      if (status.error_code() != grpc::StatusCode::UNAVAILABLE) return status;
    }
  }
  return grpc::Status(status.error_code(),
                      absl::StrCat(status.error_message(), " (every one of ", replicas.size(),
                                   " replicas, ", rounds, " rounds)"));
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

absl::StatusOr<RadarplaceClient::EmbedLimits> RadarplaceClient::CachedEmbedLimits() const {
  {
    std::lock_guard<std::mutex> lock(limits_mu_);
    if (embed_limits_) return *embed_limits_;
  }
  auto info = GetModelInfo();
  if (!info.ok()) return info.status();
  EmbedLimits limits{info->max_scans_per_request(), info->max_message_bytes()};
  std::lock_guard<std::mutex> lock(limits_mu_);
  embed_limits_ = limits;
  return limits;
}

void RadarplaceClient::ForgetEmbedLimits() const {
  std::lock_guard<std::mutex> lock(limits_mu_);
  embed_limits_.reset();
}

absl::StatusOr<std::vector<v1::Embedding>> RadarplaceClient::Embed(
    const std::vector<v1::Scan>& scans, uint32_t samples, int per_request) const {
  auto stub = v1::EmbeddingService::NewStub(embedding_->channel());
  // Within the server's advertised limits: scans per request, and half its message
  // limit in bytes (headroom for framing); older servers advertise neither.
  auto limits = CachedEmbedLimits();
  if (!limits.ok()) return limits.status();
  size_t step = static_cast<size_t>(std::max(1, per_request));
  if (limits->scans_per_request > 0) step = std::min(step, limits->scans_per_request);
  const size_t max_bytes = limits->message_bytes > 0 ? limits->message_bytes / 2 : SIZE_MAX;
  std::vector<v1::Embedding> out;
  out.reserve(scans.size());
  for (size_t first = 0; first < scans.size();) {
    v1::EmbedRequest request;
    request.set_samples(samples);
    size_t bytes = 0;
    size_t i = first;
    for (; i < scans.size() && i - first < step; ++i) {
      const size_t size = scans[i].ByteSizeLong();
      if (i > first && bytes + size > max_bytes) break;  // one scan always goes
      bytes += size;
      *request.add_scans() = scans[i];
    }
    first = i;
    v1::EmbedResponse response;
    const grpc::Status status = embedding_->CallWithRetries([&](grpc::ClientContext* context) {
      response.Clear();
      return stub->Embed(context, request, &response);
    });
    if (!status.ok()) {
      if (status.error_code() == grpc::StatusCode::RESOURCE_EXHAUSTED ||
          status.error_code() == grpc::StatusCode::INVALID_ARGUMENT) {
        ForgetEmbedLimits();
      }
      return FromGrpc(status, absl::StrCat("Embed at ", embedding_->target()));
    }
    if (response.embeddings_size() != request.scans_size()) {
      return absl::InternalError(absl::StrCat("Embed at ", embedding_->target(), ": ",
                                              request.scans_size(), " scans gave ",
                                              response.embeddings_size(), " embeddings"));
    }
    for (auto& e : *response.mutable_embeddings()) out.push_back(std::move(e));
  }
  return out;
}

absl::StatusOr<v1::LocalizeResponse> RadarplaceClient::LocalizeScan(
    const v1::LocalizeRequest& request, size_t* request_bytes, size_t* response_bytes) const {
  v1::LocalizeResponse response;
  std::string target;
  const grpc::Status status = CallReplicas(
      request.route_id(),
      [&](const Connection& shard, grpc::ClientContext* context) {
        response.Clear();
        return v1::MapService::NewStub(shard.channel())->LocalizeScan(context, request, &response);
      },
      &target);
  if (!status.ok()) {
    return FromGrpc(status,
                    absl::StrCat("LocalizeScan route '", request.route_id(), "' at ", target));
  }
  if (request_bytes) *request_bytes = request.ByteSizeLong();
  if (response_bytes) *response_bytes = response.ByteSizeLong();
  return response;
}

std::unique_ptr<LocalizeSession> RadarplaceClient::OpenLocalizeSession(const std::string& route_id,
                                                                       int window, uint32_t top_k,
                                                                       uint32_t samples) const {
  const std::vector<const Connection*> replicas = ReplicasFor(route_id);
  const size_t start = next_replica_.fetch_add(1) % replicas.size();
  const Connection* chosen = replicas[start];
  for (size_t k = 0; k < replicas.size(); ++k) {
    const Connection* replica = replicas[(start + k) % replicas.size()];
    // A channel that is failing to connect would only fail the stream; prefer another.
    if (replica->channel()->GetState(/*try_to_connect=*/true) != GRPC_CHANNEL_TRANSIENT_FAILURE) {
      chosen = replica;
      break;
    }
  }
  return std::make_unique<LocalizeSession>(*chosen, route_id, window, top_k, samples);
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
  v1::UploadTeachRunResponse response;
  std::vector<std::string> done;
  for (const Connection* shard : ReplicasFor(header.route_id())) {
    absl::Status source_error;
    int attempt = 0;
    const grpc::Status status = shard->CallWithRetries(
        [&](grpc::ClientContext* context) {
          ++attempt;
          response.Clear();
          return UploadAttempt(context, *shard, header, source, progress, attempt, &response,
                               &source_error);
        },
        shard->options().stream_deadline_s);
    if (!source_error.ok()) return source_error;
    if (!status.ok()) {
      absl::Status failed = FromGrpc(status, absl::StrCat("UploadTeachRun route '",
                                                          header.route_id(), "' at ",
                                                          shard->target()));
      if (done.empty()) return failed;
      return absl::Status(failed.code(),
                          absl::StrCat(failed.message(), " (already uploaded to ",
                                       absl::StrJoin(done, ", "), "; upload again to converge)"));
    }
    done.push_back(shard->target());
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
  std::map<std::string, size_t> by_id;  // route id -> index in listing.routes
  for (size_t i = 0; i < answers.size(); ++i) {
    auto answer = answers[i].get();
    if (!answer.ok()) {
      listing.failures.push_back(answer.status());
      continue;
    }
    for (const auto& route : answer->routes()) {
      auto [it, fresh] = by_id.emplace(route.route_id(), listing.routes.size());
      if (fresh) listing.routes.push_back({route, {}, false});
      listing.routes[it->second].shards.push_back(shards_[i]->target());
    }
  }
  for (auto& listed : listing.routes) {
    std::vector<std::string> owners;
    for (const Connection* c : ReplicasFor(listed.route.route_id())) owners.push_back(c->target());
    std::vector<std::string> held = listed.shards;
    std::sort(owners.begin(), owners.end());
    std::sort(held.begin(), held.end());
    // A shard that did not answer may hold it too; judge only what was seen.
    listed.misplaced = listing.failures.empty() ? held != owners
                                                : !std::includes(owners.begin(), owners.end(),
                                                                 held.begin(), held.end());
  }
  std::sort(listing.routes.begin(), listing.routes.end(),
            [](const ListedRoute& a, const ListedRoute& b) {
              return a.route.route_id() < b.route.route_id();
            });
  return listing;
}

absl::StatusOr<v1::RouteInfo> RadarplaceClient::GetRoute(const std::string& route_id) const {
  v1::GetRouteRequest request;
  request.set_route_id(route_id);
  v1::RouteInfo info;
  std::string target;
  const grpc::Status status = CallReplicas(
      route_id,
      [&](const Connection& shard, grpc::ClientContext* context) {
        info.Clear();
        return v1::MapService::NewStub(shard.channel())->GetRoute(context, request, &info);
      },
      &target);
  if (!status.ok()) {
    return FromGrpc(status, absl::StrCat("GetRoute '", route_id, "' at ", target));
  }
  return info;
}

absl::StatusOr<bool> RadarplaceClient::DeleteRoute(const std::string& route_id) const {
  v1::DeleteRouteRequest request;
  request.set_route_id(route_id);
  bool deleted = false;
  for (const Connection* shard : ReplicasFor(route_id)) {
    auto stub = v1::MapService::NewStub(shard->channel());
    v1::DeleteRouteResponse response;
    const grpc::Status status = shard->CallWithRetries([&](grpc::ClientContext* context) {
      return stub->DeleteRoute(context, request, &response);
    });
    if (!status.ok()) {
      return FromGrpc(status, absl::StrCat("DeleteRoute '", route_id, "' at ", shard->target()));
    }
    deleted = deleted || response.deleted();
  }
  return deleted;
}

}  // namespace radarplace::client
