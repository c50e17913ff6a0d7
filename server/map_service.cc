#include "server/map_service.h"

#include <cmath>
#include <limits>

#include "absl/strings/str_cat.h"
#include "server/embedding_core.h"
#include "server/embedding_source.h"
#include "server/grpc_status.h"
#include "server/localizer.h"
#include "server/metrics.h"
#include "server/route_store.h"
#include "server/scan_decoder.h"
#include "server/stream_tracker.h"
#include "spdlog/spdlog.h"

namespace radarplace::server {

namespace {

// Raw teach scans are embedded in groups of this many, so an upload feeds the
// dynamic batcher full batches instead of one scan at a time.
constexpr int kUploadEmbedGroup = 16;
// Upper bound on places in one upload (memory guard: 4096 floats × 2 × 4 B = 32 kB each).
constexpr size_t kMaxPlacesPerUpload = 200'000;

grpc::Status Bad(grpc::StatusCode code, const std::string& message) {
  return grpc::Status(code, message);
}

// NOT_FOUND, or UNAVAILABLE with the reason for a route that is on disk but failed to
// load (quarantined).
absl::Status RouteNotFound(const RouteStore& routes, const std::string& route_id) {
  if (auto reason = routes.UnavailableReason(route_id)) {
    return absl::UnavailableError(absl::StrCat("route_id: route ", QuoteUserString(route_id),
                                               " is unavailable: ", *reason));
  }
  return absl::NotFoundError(absl::StrCat("route_id: no route ", QuoteUserString(route_id)));
}

place::Place ToPlace(const v1::Embedding& embedding, const v1::Pose& pose,
                     const std::string& run) {
  place::Place p;
  p.mean.assign(embedding.mean().begin(), embedding.mean().end());
  p.variance.assign(embedding.variance().begin(), embedding.variance().end());
  p.timestamp_us = embedding.timestamp_us();
  p.pose.x = pose.x_m();
  p.pose.y = pose.y_m();
  p.pose.yaw = pose.yaw_rad();
  p.run = run;
  if (embedding.has_scan_context()) p.scan_context = embedding.scan_context().SerializeAsString();
  return p;
}

absl::Status ValidatePose(const v1::Pose& pose, const std::string& field) {
  if (!std::isfinite(pose.x_m()) || !std::isfinite(pose.y_m()) || !std::isfinite(pose.yaw_rad())) {
    return absl::InvalidArgumentError(absl::StrCat(field, ".pose: not finite"));
  }
  return absl::OkStatus();
}

}  // namespace

grpc::Status MapServiceImpl::Admit(const grpc::ServerContext& context, Role role,
                                   const char* what) const {
  if (grpc::Status s = ctx_->tokens.Check(context, role, what); !s.ok()) return s;
  if (!ctx_->is_ready()) {
    return Bad(grpc::StatusCode::UNAVAILABLE, "server is still loading the model and routes");
  }
  return grpc::Status::OK;
}

MapServiceImpl::MapServiceImpl(const ServiceContext* context)
    : ctx_(context),
      sequences_(std::make_unique<RouteSequences>(context->options.rank_by)),
      odometry_decoders_(std::make_unique<ScanDecoders>()) {}

absl::StatusOr<v1::LocalizeResponse> MapServiceImpl::Localize(
    const v1::LocalizeRequest& request, absl::Time deadline, const std::string& field,
    std::shared_ptr<const RouteSnapshot>* route_out, std::vector<v1::Embedding>* views_out) const {
  if (request.route_id().empty()) {
    return absl::InvalidArgumentError(absl::StrCat(field, "route_id: empty"));
  }
  auto route = ctx_->routes->Get(request.route_id());
  if (!route) return RouteNotFound(*ctx_->routes, request.route_id());
  if (request.top_k() > kMaxTopK) {
    return absl::InvalidArgumentError(
        absl::StrCat(field, "top_k: expected 0..", kMaxTopK, ", got ", request.top_k()));
  }
  std::vector<v1::Embedding> views;  // as driven first, then the other query views
  switch (request.query_case()) {
    case v1::LocalizeRequest::kEmbedding:
      views.push_back(request.embedding());
      break;
    case v1::LocalizeRequest::kScan: {
      if (ctx_->embedding_source == nullptr) {
        return absl::FailedPreconditionError(
            absl::StrCat(field, "scan: this server has no embedding model; send an embedding"));
      }
      if (request.samples() > kMaxSamples) {
        return absl::InvalidArgumentError(
            absl::StrCat(field, "samples: expected 0..", kMaxSamples, ", got ", request.samples()));
      }
      auto info = ctx_->embedding_source->Info();
      if (!info.ok()) return info.status();
      const uint32_t headings = std::max<uint32_t>(1, info->query_headings());
      const bool lateral = info->query_lateral_search_m() > 0;
      const uint32_t want = headings * (lateral ? 3 : 1);  // the query's views
      v1::EmbedRequest embed;
      *embed.add_scans() = request.scan();
      embed.set_samples(request.samples());
      embed.set_headings(headings);
      embed.set_lateral_search_m(info->query_lateral_search_m());
      auto embedded = ctx_->embedding_source->Embed(embed, deadline);
      if (!embedded.ok()) {
        // Messages name "scans[0]": say which request field that was.
        return absl::Status(embedded.status().code(),
                            absl::StrCat(field, "scan: ", embedded.status().message()));
      }
      if (embedded->embeddings_size() < 1 ||
          static_cast<uint32_t>(embedded->embeddings_size()) > want) {
        return absl::InternalError(absl::StrCat("embedding service returned ",
                                                embedded->embeddings_size(),
                                                " families for one scan of ", want, " views"));
      }
      for (v1::Embedding& e : *embedded->mutable_embeddings()) views.push_back(std::move(e));
      break;
    }
    default:
      return absl::InvalidArgumentError(absl::StrCat(field, "query: set scan or embedding"));
  }
  for (const v1::Embedding& query : views) {
    if (absl::Status s = ValidateFamily(query, route->info.model_id(),
                                        static_cast<int>(route->info.dim()), field + "embedding");
        !s.ok()) {
      return s;
    }
  }
  auto response = LocalizeFamily(*route, views, request.top_k(),
                                 ctx_->options.localize_candidates,
                                 ctx_->options.default_thresholds, ctx_->options.rank_by,
                                 ctx_->options.scan_context_rerank);
  if (route_out) *route_out = route;
  if (views_out) *views_out = std::move(views);
  return response;
}

grpc::Status MapServiceImpl::LocalizeScan(grpc::ServerContext* context,
                                          const v1::LocalizeRequest* request,
                                          v1::LocalizeResponse* response) {
  CallRecorder recorder(ctx_->metrics, "MapService/LocalizeScan");
  if (grpc::Status s = Admit(*context, Role::kVehicle, "LocalizeScan"); !s.ok()) {
    return recorder.Done(s);
  }
  auto result = Localize(*request, CallDeadline(*context), "");
  if (!result.ok()) return recorder.Done(ToGrpcStatus(result.status()));
  if (ctx_->metrics) ctx_->metrics->RecordLocalization(result->accepted());
  *response = std::move(*result);
  return recorder.Done(grpc::Status::OK);
}

grpc::Status MapServiceImpl::LocalizeStream(
    grpc::ServerContext* context,
    grpc::ServerReaderWriter<v1::LocalizeResponse, v1::LocalizeRequest>* stream) {
  CallRecorder recorder(ctx_->metrics, "MapService/LocalizeStream");
  StreamRecorder open_stream(ctx_->metrics);
  if (grpc::Status s = Admit(*context, Role::kVehicle, "LocalizeStream"); !s.ok()) {
    return recorder.Done(s);
  }
  v1::LocalizeRequest request;
  uint64_t sequence = 0;
  StreamTrackerOptions tracking;
  tracking.rank_by = ctx_->options.rank_by;
  tracking.accept_confidence = ctx_->options.stream_accept_confidence;
  if (ctx_->options.stream_radar_odometry) tracking.decoders = odometry_decoders_.get();
  StreamTracker tracker(sequences_.get(), tracking);
  while (stream->Read(&request)) {
    CallRecorder message(ctx_->metrics, "MapService/LocalizeStream.message");
    // A bad message ends the stream with its status (naming the message), after the
    // responses to every earlier message have been written.
    const std::string field = absl::StrCat("requests[", sequence, "].");
    std::shared_ptr<const RouteSnapshot> route;
    std::vector<v1::Embedding> views;
    auto result = Localize(request, CallDeadline(*context), field, &route, &views);
    if (result.ok() && ctx_->options.stream_sequence) {
      if (request.has_scan() && ctx_->embedding_source != nullptr) {
        if (auto info = ctx_->embedding_source->Info(); info.ok()) {
          tracker.SetScanGeometry(static_cast<int>(info->width()), info->metres_per_pixel());
        }
      }
      if (absl::Status s = tracker.Track(request, *route, views, field, &*result); !s.ok()) {
        result = s;
      }
    }
    if (!result.ok()) {
      message.Done(ToGrpcStatus(result.status()));
      return recorder.Done(ToGrpcStatus(result.status()));
    }
    result->set_sequence(sequence);
    message.Done(grpc::Status::OK);
    if (ctx_->metrics) ctx_->metrics->RecordLocalization(result->accepted());
    if (!stream->Write(*result)) {
      return recorder.Done(Bad(grpc::StatusCode::CANCELLED, "client went away"));
    }
    ++sequence;
  }
  if (context->IsCancelled()) return recorder.Done(Bad(grpc::StatusCode::CANCELLED, "cancelled"));
  return recorder.Done(grpc::Status::OK);
}

grpc::Status MapServiceImpl::UploadTeachRun(grpc::ServerContext* context,
                                            grpc::ServerReader<v1::UploadTeachRunRequest>* reader,
                                            v1::UploadTeachRunResponse* response) {
  CallRecorder recorder(ctx_->metrics, "MapService/UploadTeachRun");
  if (grpc::Status s = Admit(*context, Role::kOperator, "UploadTeachRun"); !s.ok()) {
    return recorder.Done(s);
  }
  const absl::Time deadline = CallDeadline(*context);
  v1::UploadTeachRunRequest message;
  if (!reader->Read(&message)) {
    return recorder.Done(Bad(grpc::StatusCode::INVALID_ARGUMENT, "stream: empty (send a header)"));
  }
  if (!message.has_header()) {
    return recorder.Done(
        Bad(grpc::StatusCode::INVALID_ARGUMENT, "stream: the first message must be a header"));
  }
  TeachRun run;
  run.header = message.header();
  const v1::TeachRunHeader& header = run.header;
  if (absl::Status s = ValidateName(header.route_id(), "header.route_id"); !s.ok()) {
    return recorder.Done(ToGrpcStatus(s));
  }
  if (absl::Status s = ValidateName(header.run_name(), "header.run_name"); !s.ok()) {
    return recorder.Done(ToGrpcStatus(s));
  }
  if (auto reason = ctx_->routes->UnavailableReason(header.route_id());
      reason.has_value() && !header.replace()) {
    return recorder.Done(Bad(grpc::StatusCode::FAILED_PRECONDITION,
                             absl::StrCat("header.route_id: route \"", header.route_id(),
                                          "\" is unavailable (", *reason,
                                          "); repair or delete it, or upload with replace=true")));
  }
  // The model the run must match: the existing route's (appending), else this server's
  // model, else the first embedding's.
  auto existing = header.replace() ? nullptr : ctx_->routes->Get(header.route_id());
  std::string model_id;
  int dim = 0;
  if (existing) {
    model_id = existing->info.model_id();
    dim = static_cast<int>(existing->info.dim());
  } else if (ctx_->embedding_source != nullptr) {
    if (auto info = ctx_->embedding_source->Info(); info.ok()) {
      model_id = info->model_id();
      dim = static_cast<int>(info->dim());
    }
  }

  std::vector<v1::TeachPlace> held;                  // owns the pending places
  held.reserve(kUploadEmbedGroup);
  // A group is also kept under the message limit: with a remote embedding service the
  // group travels as one EmbedRequest (16 cropped Oxford scans are ~13 MB).
  const size_t group_bytes = static_cast<size_t>(ctx_->options.max_message_bytes) / 2;
  size_t held_bytes = 0;
  int64_t last_timestamp = std::numeric_limits<int64_t>::min();
  size_t index = 0;

  auto accept = [&](const v1::Embedding& embedding, const v1::Pose& pose,
                    size_t place_index) -> absl::Status {
    const std::string field = absl::StrCat("places[", place_index, "]");
    if (model_id.empty()) {
      model_id = embedding.model_id();
      dim = embedding.mean_size();
    }
    if (absl::Status s = ValidateFamily(embedding, model_id, dim, field + ".embedding"); !s.ok()) {
      return s;
    }
    if (embedding.timestamp_us() < last_timestamp) {
      return absl::InvalidArgumentError(absl::StrCat(field, ".timestamp_us: ",
                                                     embedding.timestamp_us(), " before the previous place's ",
                                                     last_timestamp, " (send places in time order)"));
    }
    last_timestamp = embedding.timestamp_us();
    run.places.push_back(ToPlace(embedding, pose, header.run_name()));
    return absl::OkStatus();
  };
  auto flush = [&]() -> absl::Status {
    if (held.empty()) return absl::OkStatus();
    v1::EmbedRequest embed;
    for (const auto& p : held) *embed.add_scans() = p.scan();
    auto embedded = ctx_->embedding_source->Embed(embed, deadline);
    const size_t first = index - held.size();
    if (!embedded.ok()) {
      return absl::Status(embedded.status().code(),
                          absl::StrCat("places[", first, "..", index - 1, "].scan: ",
                                       embedded.status().message()));
    }
    for (size_t i = 0; i < held.size(); ++i) {
      if (absl::Status s = accept(embedded->embeddings(static_cast<int>(i)), held[i].pose(), first + i);
          !s.ok()) {
        return s;
      }
    }
    held.clear();
    held_bytes = 0;
    return absl::OkStatus();
  };

  while (reader->Read(&message)) {
    if (!message.has_place()) {
      return recorder.Done(Bad(grpc::StatusCode::INVALID_ARGUMENT,
                               absl::StrCat("places[", index, "]: a second header")));
    }
    if (index >= kMaxPlacesPerUpload) {
      return recorder.Done(Bad(grpc::StatusCode::RESOURCE_EXHAUSTED,
                               absl::StrCat("places: more than ", kMaxPlacesPerUpload,
                                            " in one upload; split the run")));
    }
    v1::TeachPlace* place = message.mutable_place();
    const std::string field = absl::StrCat("places[", index, "]");
    if (absl::Status s = ValidatePose(place->pose(), field); !s.ok()) {
      return recorder.Done(ToGrpcStatus(s));
    }
    absl::Status status;
    switch (place->content_case()) {
      case v1::TeachPlace::kEmbedding:
        if (absl::Status s = flush(); !s.ok()) return recorder.Done(ToGrpcStatus(s));
        status = accept(place->embedding(), place->pose(), index);
        ++index;
        break;
      case v1::TeachPlace::kScan:
        if (ctx_->embedding_source == nullptr) {
          status = absl::FailedPreconditionError(
              absl::StrCat(field, ".scan: this server has no embedding model; send embeddings"));
          break;
        }
        if (!held.empty() && held_bytes + place->scan().ByteSizeLong() > group_bytes) {
          status = flush();
          if (!status.ok()) break;
        }
        held_bytes += place->scan().ByteSizeLong();
        held.push_back(std::move(*place));
        ++index;
        if (held.size() >= kUploadEmbedGroup) status = flush();
        break;
      default:
        status = absl::InvalidArgumentError(absl::StrCat(field, ": set scan or embedding"));
    }
    if (!status.ok()) return recorder.Done(ToGrpcStatus(status));
  }
  // Read() is false both after the client's WritesDone and when the stream broke;
  // only the former commits.
  if (context->IsCancelled()) {
    spdlog::warn("upload route {} run {}: stream broken after {} places; nothing committed",
                 header.route_id(), header.run_name(), index);
    return recorder.Done(Bad(grpc::StatusCode::CANCELLED, "upload stream broken; nothing committed"));
  }
  if (absl::Status s = flush(); !s.ok()) return recorder.Done(ToGrpcStatus(s));
  if (run.places.empty()) {
    return recorder.Done(Bad(grpc::StatusCode::INVALID_ARGUMENT, "places: the teach run has none"));
  }
  run.model_id = model_id;
  run.dim = dim;
  const size_t added = run.places.size();
  auto committed = ctx_->routes->Commit(std::move(run));
  if (!committed.ok()) return recorder.Done(ToGrpcStatus(committed.status()));
  *response->mutable_route() = (*committed)->info;
  response->set_places_added(added);
  return recorder.Done(grpc::Status::OK);
}

grpc::Status MapServiceImpl::ListRoutes(grpc::ServerContext* context,
                                        const v1::ListRoutesRequest* request,
                                        v1::ListRoutesResponse* response) {
  CallRecorder recorder(ctx_->metrics, "MapService/ListRoutes");
  if (grpc::Status s = Admit(*context, Role::kVehicle, "ListRoutes"); !s.ok()) {
    return recorder.Done(s);
  }
  for (const auto& route : ctx_->routes->List()) *response->add_routes() = route->info;
  for (const auto& [id, reason] : ctx_->routes->Unavailable()) {
    v1::UnavailableRoute* out = response->add_unavailable();
    out->set_route_id(id);
    out->set_reason(reason);
  }
  return recorder.Done(grpc::Status::OK);
}

grpc::Status MapServiceImpl::GetRoute(grpc::ServerContext* context,
                                      const v1::GetRouteRequest* request, v1::RouteInfo* response) {
  CallRecorder recorder(ctx_->metrics, "MapService/GetRoute");
  if (grpc::Status s = Admit(*context, Role::kVehicle, "GetRoute"); !s.ok()) {
    return recorder.Done(s);
  }
  if (request->route_id().empty()) {
    return recorder.Done(Bad(grpc::StatusCode::INVALID_ARGUMENT, "route_id: empty"));
  }
  auto route = ctx_->routes->Get(request->route_id());
  if (!route) return recorder.Done(ToGrpcStatus(RouteNotFound(*ctx_->routes, request->route_id())));
  *response = route->info;
  return recorder.Done(grpc::Status::OK);
}

grpc::Status MapServiceImpl::DeleteRoute(grpc::ServerContext* context,
                                         const v1::DeleteRouteRequest* request,
                                         v1::DeleteRouteResponse* response) {
  CallRecorder recorder(ctx_->metrics, "MapService/DeleteRoute");
  if (grpc::Status s = Admit(*context, Role::kOperator, "DeleteRoute"); !s.ok()) {
    return recorder.Done(s);
  }
  auto deleted = ctx_->routes->Delete(request->route_id());
  if (!deleted.ok()) return recorder.Done(ToGrpcStatus(deleted.status()));
  if (!*deleted) return recorder.Done(ToGrpcStatus(RouteNotFound(*ctx_->routes, request->route_id())));
  response->set_deleted(true);
  return recorder.Done(grpc::Status::OK);
}

}  // namespace radarplace::server
