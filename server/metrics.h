// Prometheus metrics of the server and the /metrics endpoint that exposes them.
//
// radarplace_requests_total{method,code}, radarplace_request_seconds{method} (histogram),
// radarplace_embed_batch_images (histogram), radarplace_embed_queue_images (gauge),
// radarplace_routes, radarplace_places (gauges), radarplace_localize_stream_messages_total.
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
  void SetRoutes(int routes, int64_t places);
  // The text exposition format, as /metrics serves it.
  std::string Serialize() const;

 private:
  std::shared_ptr<prometheus::Registry> registry_;
  prometheus::Family<prometheus::Counter>* requests_;
  prometheus::Family<prometheus::Histogram>* latency_;
  prometheus::Histogram* batch_images_;
  prometheus::Gauge* queue_images_;
  prometheus::Gauge* routes_;
  prometheus::Gauge* places_;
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

// "OK", "INVALID_ARGUMENT", ... for labels and logs.
const char* StatusCodeName(grpc::StatusCode code);

}  // namespace radarplace::server
