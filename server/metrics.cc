#include "server/metrics.h"

#include <prometheus/counter.h>
#include <prometheus/gauge.h>
#include <prometheus/histogram.h>
#include <prometheus/registry.h>
#include <prometheus/text_serializer.h>

#include <exception>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "server/metrics_http.h"
#include "spdlog/spdlog.h"

namespace radarplace::server {

namespace {

prometheus::Histogram::BucketBoundaries LatencyBuckets() {
  // 100 µs … ~13 s, doubling: localize is sub-millisecond in-process, embeds take longer.
  prometheus::Histogram::BucketBoundaries buckets;
  for (double b = 1e-4; b < 15.0; b *= 2.0) buckets.push_back(b);
  return buckets;
}

}  // namespace

ServerMetrics::ServerMetrics() : registry_(std::make_shared<prometheus::Registry>()) {
  requests_ = &prometheus::BuildCounter()
                   .Name("radarplace_requests_total")
                   .Help("Finished calls (stream messages for LocalizeStream) by method and code")
                   .Register(*registry_);
  latency_ = &prometheus::BuildHistogram()
                  .Name("radarplace_request_seconds")
                  .Help("Call latency by method, seconds")
                  .Register(*registry_);
  batch_images_ = &prometheus::BuildHistogram()
                       .Name("radarplace_embed_batch_images")
                       .Help("Images per network call of the dynamic batcher")
                       .Register(*registry_)
                       .Add({}, prometheus::Histogram::BucketBoundaries{1, 2, 4, 8, 16, 32, 64, 128});
  queue_images_ = &prometheus::BuildGauge()
                       .Name("radarplace_embed_queue_images")
                       .Help("Images waiting in the embedding queue")
                       .Register(*registry_)
                       .Add({});
  routes_ = &prometheus::BuildGauge()
                 .Name("radarplace_routes")
                 .Help("Routes loaded")
                 .Register(*registry_)
                 .Add({});
  unavailable_routes_ = &prometheus::BuildGauge()
                             .Name("radarplace_routes_unavailable")
                             .Help("Routes on disk that failed to load (quarantined, not served)")
                             .Register(*registry_)
                             .Add({});
  places_ = &prometheus::BuildGauge()
                 .Name("radarplace_places")
                 .Help("Places over all loaded routes")
                 .Register(*registry_)
                 .Add({});
  serving_ = &prometheus::BuildGauge()
                  .Name("radarplace_serving")
                  .Help("1 once the model and the routes have loaded (health SERVING), else 0")
                  .Register(*registry_)
                  .Add({});
  // Both children exist from the start, so a rate over either is defined (0) before
  // the first query of its kind.
  auto& localizations = prometheus::BuildCounter()
                            .Name("radarplace_localizations_total")
                            .Help("Answered localization queries by whether the best match "
                                  "passed the route's acceptance thresholds")
                            .Register(*registry_);
  accepted_ = &localizations.Add({{"accepted", "true"}});
  rejected_ = &localizations.Add({{"accepted", "false"}});
  open_streams_ = &prometheus::BuildGauge()
                       .Name("radarplace_localize_streams")
                       .Help("LocalizeStream sessions open")
                       .Register(*registry_)
                       .Add({});
}

ServerMetrics::~ServerMetrics() = default;  // stops the endpoint before the registry goes

absl::Status ServerMetrics::StartExposer(const std::string& address) {
  auto http = std::make_unique<MetricsHttpServer>([this] { return Serialize(); });
  if (absl::Status s = http->Start(address); !s.ok()) return s;
  http_ = std::move(http);
  return absl::OkStatus();
}

int ServerMetrics::exposer_port() const { return http_ ? http_->port() : 0; }

void ServerMetrics::RecordCall(const std::string& method, grpc::StatusCode code, double seconds) {
  requests_->Add({{"method", method}, {"code", StatusCodeName(code)}}).Increment();
  latency_->Add({{"method", method}}, LatencyBuckets()).Observe(seconds);
}

void ServerMetrics::RecordBatch(int images) { batch_images_->Observe(images); }
void ServerMetrics::SetQueueDepth(int images) { queue_images_->Set(images); }
void ServerMetrics::SetRoutes(int routes, int64_t places, int unavailable) {
  routes_->Set(routes);
  unavailable_routes_->Set(unavailable);
  places_->Set(static_cast<double>(places));
}

void ServerMetrics::SetServing(bool serving) { serving_->Set(serving ? 1 : 0); }
void ServerMetrics::RecordLocalization(bool accepted) {
  (accepted ? accepted_ : rejected_)->Increment();
}
void ServerMetrics::AddOpenStreams(int delta) {
  if (delta >= 0) {
    open_streams_->Increment(delta);
  } else {
    open_streams_->Decrement(-delta);
  }
}

std::string ServerMetrics::Serialize() const {
  return prometheus::TextSerializer().Serialize(registry_->Collect());
}

grpc::Status CallRecorder::Done(grpc::Status status) {
  double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  if (metrics_ != nullptr) metrics_->RecordCall(method_, status.error_code(), seconds);
  if (status.ok()) {
    spdlog::debug("call {} OK {:.3f} ms", method_, seconds * 1e3);
  } else {
    spdlog::info("call {} {} {:.3f} ms: {}", method_, StatusCodeName(status.error_code()),
                 seconds * 1e3, status.error_message());
  }
  return status;
}

const char* StatusCodeName(grpc::StatusCode code) {
  switch (code) {
    case grpc::StatusCode::OK: return "OK";
    case grpc::StatusCode::CANCELLED: return "CANCELLED";
    case grpc::StatusCode::UNKNOWN: return "UNKNOWN";
    case grpc::StatusCode::INVALID_ARGUMENT: return "INVALID_ARGUMENT";
    case grpc::StatusCode::DEADLINE_EXCEEDED: return "DEADLINE_EXCEEDED";
    case grpc::StatusCode::NOT_FOUND: return "NOT_FOUND";
    case grpc::StatusCode::ALREADY_EXISTS: return "ALREADY_EXISTS";
    case grpc::StatusCode::PERMISSION_DENIED: return "PERMISSION_DENIED";
    case grpc::StatusCode::RESOURCE_EXHAUSTED: return "RESOURCE_EXHAUSTED";
    case grpc::StatusCode::FAILED_PRECONDITION: return "FAILED_PRECONDITION";
    case grpc::StatusCode::ABORTED: return "ABORTED";
    case grpc::StatusCode::OUT_OF_RANGE: return "OUT_OF_RANGE";
    case grpc::StatusCode::UNIMPLEMENTED: return "UNIMPLEMENTED";
    case grpc::StatusCode::INTERNAL: return "INTERNAL";
    case grpc::StatusCode::UNAVAILABLE: return "UNAVAILABLE";
    case grpc::StatusCode::DATA_LOSS: return "DATA_LOSS";
    case grpc::StatusCode::UNAUTHENTICATED: return "UNAUTHENTICATED";
    default: return "UNKNOWN";
  }
}

}  // namespace radarplace::server
