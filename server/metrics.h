// Prometheus metrics of the server and the /metrics endpoint that exposes them.
//
// radarplace_requests_total{method,code}, radarplace_request_seconds{method} (histogram;
// each LocalizeStream message counts as method "MapService/LocalizeStream.message"),
// radarplace_embed_batch_images (histogram), radarplace_embed_queue_images (gauge),
// radarplace_routes, radarplace_places (gauges), radarplace_serving (gauge: 1 once the
// model and routes have loaded, as health's SERVING), radarplace_localizations_total
// {accepted="true"|"false"} (answered queries by acceptance) and
// radarplace_localize_streams (gauge: LocalizeStream sessions open). deploy/kubernetes/
// monitoring's dashboard and alerts read exactly these.
//
// Thread-safe: every method may be called concurrently.
#pragma once

#include <chrono>
#include <memory>
#include <string>
#include <utility>

#include <grpcpp/support/status.h>

#include "absl/status/status.h"

namespace prometheus {
class Registry;
class Gauge;
class Counter;
class Histogram;
template <typename T>
class Family;
}  // namespace prometheus

namespace radarplace::server {

class MetricsHttpServer;

class ServerMetrics {
 public:
  ServerMetrics();
  ~ServerMetrics();

  // Serves GET /metrics on `address` ("host:port", port 0 = OS picks).
  absl::Status StartExposer(const std::string& address);
  int exposer_port() const;  // 0 when not exposed

  // One finished call (or one message of a stream) of `method` ("MapService/LocalizeScan").
  void RecordCall(const std::string& method, grpc::StatusCode code, double seconds);
  void RecordBatch(int images);
  void SetQueueDepth(int images);
  void SetRoutes(int routes, int64_t places, int unavailable);
  void SetServing(bool serving);
  // One answered localization (unary or one stream message) and whether it was accepted.
  void RecordLocalization(bool accepted);
  // +1 when a LocalizeStream opens, -1 when it ends (see StreamRecorder).
  void AddOpenStreams(int delta);
  // The text exposition format, as /metrics serves it.
  std::string Serialize() const;

 private:
  std::shared_ptr<prometheus::Registry> registry_;
  prometheus::Family<prometheus::Counter>* requests_;
  prometheus::Family<prometheus::Histogram>* latency_;
  prometheus::Histogram* batch_images_;
  prometheus::Gauge* queue_images_;
  prometheus::Gauge* routes_;
  prometheus::Gauge* unavailable_routes_;
  prometheus::Gauge* places_;
  prometheus::Gauge* serving_;
  prometheus::Counter* accepted_;
  prometheus::Counter* rejected_;
  prometheus::Gauge* open_streams_;
  std::unique_ptr<MetricsHttpServer> http_;  // last: destroyed first, before what it reads
};

// Times one call and records it with the status it returns:
//   CallRecorder rec(metrics, "MapService/GetRoute"); ... return rec.Done(status);
class CallRecorder {
 public:
  CallRecorder(ServerMetrics* metrics, std::string method)
      : metrics_(metrics), method_(std::move(method)), start_(std::chrono::steady_clock::now()) {}
  grpc::Status Done(grpc::Status status);

 private:
  ServerMetrics* metrics_;
  std::string method_;
  std::chrono::steady_clock::time_point start_;
};

// Counts one open LocalizeStream for its lifetime.
class StreamRecorder {
 public:
  explicit StreamRecorder(ServerMetrics* metrics) : metrics_(metrics) {
    if (metrics_ != nullptr) metrics_->AddOpenStreams(1);
  }
  ~StreamRecorder() {
    if (metrics_ != nullptr) metrics_->AddOpenStreams(-1);
  }
  StreamRecorder(const StreamRecorder&) = delete;
  StreamRecorder& operator=(const StreamRecorder&) = delete;

 private:
  ServerMetrics* metrics_;
};

// "OK", "INVALID_ARGUMENT", ... for labels and logs.
const char* StatusCodeName(grpc::StatusCode code);

}  // namespace radarplace::server
