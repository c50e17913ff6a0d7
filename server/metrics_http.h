// A minimal HTTP/1.0 endpoint that serves GET /metrics (Prometheus text format).
//
// prometheus-cpp's own Exposer (civetweb) cannot start its threads in a process that
// links libtorch_cpu ("Cannot create threads"), and the server always links the model,
// so the scrape endpoint is this small loop instead: one thread, one connection at a
// time (scrapes are seconds apart), 2 s socket timeouts so a stalled client cannot
// wedge it.
//
// Thread-safe: Start/Stop from one owner thread; `render` is called on the serving thread.
#pragma once

#include <atomic>
#include <functional>
#include <string>
#include <thread>

#include "absl/status/status.h"

namespace radarplace::server {

class MetricsHttpServer {
 public:
  explicit MetricsHttpServer(std::function<std::string()> render) : render_(std::move(render)) {}
  ~MetricsHttpServer() { Stop(); }

  // Listens on "host:port" (IPv4 literal, "localhost" or "0.0.0.0"; port 0 = any).
  absl::Status Start(const std::string& address);
  void Stop();
  int port() const { return port_; }

 private:
  void Serve();
  void Answer(int connection);

  std::function<std::string()> render_;
  int listen_fd_ = -1;
  int wake_fds_[2] = {-1, -1};  // a pipe that interrupts poll() on Stop
  int port_ = 0;
  std::thread thread_;
};

}  // namespace radarplace::server
