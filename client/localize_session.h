// A vehicle's localization session: one bidirectional LocalizeStream to the shard
// that owns the route. The vehicle sends scans as they arrive and receives one
// result per scan, in send order.
//
// Flow control: at most `window` scans are awaiting their result; Send blocks while
// the window is full, so a vehicle that outruns the service slows to the service's
// pace instead of queueing scans without bound (and its results stay fresh).
// Results that have arrived wait in the session until Receive takes them.
//
// Thread-safety: one thread may Send while another Receives; Send and Finish must
// not be called concurrently with themselves.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "grpcpp/client_context.h"
#include "grpcpp/support/sync_stream.h"
#include "radarplace/v1/map.grpc.pb.h"

namespace radarplace::client {

class Connection;

struct LocalizeResult {
  v1::LocalizeResponse response;
  uint64_t sequence = 0;       // 0-based position in the session
  double latency_s = 0;        // from Send to the result's arrival
  size_t request_bytes = 0;    // serialised request size
  size_t response_bytes = 0;   // serialised response size
};

class LocalizeSession {
 public:
  // Opens the stream on `connection` (use RadarplaceClient::OpenLocalizeSession).
  LocalizeSession(const Connection& connection, std::string route_id, int window,
                  uint32_t top_k, uint32_t samples);
  ~LocalizeSession();  // cancels the stream if Finish was not called
  LocalizeSession(const LocalizeSession&) = delete;
  LocalizeSession& operator=(const LocalizeSession&) = delete;

  const std::string& route_id() const { return route_id_; }
  int window() const { return window_; }

  // Sends one scan; blocks while `window` results are outstanding. Errors when the
  // stream has failed (the stream's status) or was finished.
  absl::Status Send(const v1::Scan& scan);
  // The same with the vehicle's motion since its previous scan (the server's sequence
  // filter uses it; see LocalizeRequest.odometry).
  absl::Status Send(const v1::Scan& scan, const v1::Odometry& odometry);
  // A precomputed family instead of a scan (the map service then only searches and
  // filters); `odometry` may be null.
  absl::Status SendEmbedding(const v1::Embedding& embedding, const v1::Odometry* odometry);
  // The next result in send order; blocks until it arrives. OUT_OF_RANGE when every
  // sent scan's result has been received and the session is finished; the stream's
  // status when it failed.
  absl::StatusOr<LocalizeResult> Receive();
  // Results sent but not yet received (arrived or in flight).
  uint64_t pending() const;
  // Half-closes the stream and waits for the server to end it. Results already
  // arrived stay available to Receive. Returns the stream's final status.
  absl::Status Finish();

 private:
  void ReadLoop();
  absl::Status SendRequest(v1::LocalizeRequest request, const v1::Odometry* odometry);

  const Connection& connection_;
  std::string route_id_;
  int window_;
  uint32_t top_k_;
  uint32_t samples_;
  grpc::ClientContext context_;
  std::unique_ptr<v1::MapService::Stub> stub_;
  std::unique_ptr<grpc::ClientReaderWriter<v1::LocalizeRequest, v1::LocalizeResponse>> stream_;
  std::thread reader_;

  mutable std::mutex mutex_;
  std::condition_variable changed_;
  uint64_t sent_ = 0;
  uint64_t arrived_ = 0;
  uint64_t received_ = 0;
  bool writes_done_ = false;
  bool stream_ended_ = false;
  absl::Status stream_status_;
  std::deque<std::chrono::steady_clock::time_point> send_times_;  // of unanswered scans
  std::deque<size_t> send_bytes_;
  std::deque<LocalizeResult> arrived_results_;
};

}  // namespace radarplace::client
