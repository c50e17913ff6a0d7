#include "client/localize_session.h"

#include "absl/strings/str_cat.h"
#include "client/connection.h"

namespace radarplace::client {

LocalizeSession::LocalizeSession(const Connection& connection, std::string route_id, int window,
                                 uint32_t top_k, uint32_t samples)
    : connection_(connection), route_id_(std::move(route_id)), window_(window < 1 ? 1 : window),
      top_k_(top_k), samples_(samples), stub_(v1::MapService::NewStub(connection.channel())) {
  connection_.Prepare(&context_, connection_.options().stream_deadline_s);
  stream_ = stub_->LocalizeStream(&context_);
  reader_ = std::thread([this] { ReadLoop(); });
}

LocalizeSession::~LocalizeSession() {
  bool ended;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    ended = stream_ended_;
  }
  if (!ended) context_.TryCancel();
  if (reader_.joinable()) reader_.join();
}

void LocalizeSession::ReadLoop() {
  v1::LocalizeResponse response;
  while (stream_->Read(&response)) {
    const auto now = std::chrono::steady_clock::now();
    std::lock_guard<std::mutex> lock(mutex_);
    LocalizeResult result;
    result.sequence = arrived_;
    if (!send_times_.empty()) {
      result.latency_s = std::chrono::duration<double>(now - send_times_.front()).count();
      result.request_bytes = send_bytes_.front();
      send_times_.pop_front();
      send_bytes_.pop_front();
    }
    result.response_bytes = response.ByteSizeLong();
    result.response = std::move(response);
    response = v1::LocalizeResponse();
    arrived_results_.push_back(std::move(result));
    ++arrived_;
    changed_.notify_all();
  }
  const grpc::Status status = stream_->Finish();
  std::lock_guard<std::mutex> lock(mutex_);
  stream_ended_ = true;
  stream_status_ = FromGrpc(status, absl::StrCat("LocalizeStream route '", route_id_, "' at ",
                                                 connection_.target()));
  if (stream_status_.ok() && arrived_ < sent_) {
    stream_status_ = absl::DataLossError(absl::StrCat(
        "LocalizeStream route '", route_id_, "': server ended the stream after ", arrived_,
        " of ", sent_, " results"));
  }
  changed_.notify_all();
}

absl::Status LocalizeSession::Send(const v1::Scan& scan) {
  v1::LocalizeRequest request;
  *request.mutable_scan() = scan;
  return SendRequest(std::move(request), nullptr);
}

absl::Status LocalizeSession::Send(const v1::Scan& scan, const v1::Odometry& odometry) {
  v1::LocalizeRequest request;
  *request.mutable_scan() = scan;
  return SendRequest(std::move(request), &odometry);
}

absl::Status LocalizeSession::SendEmbedding(const v1::Embedding& embedding,
                                            const v1::Odometry* odometry) {
  v1::LocalizeRequest request;
  *request.mutable_embedding() = embedding;
  return SendRequest(std::move(request), odometry);
}

absl::Status LocalizeSession::SendRequest(v1::LocalizeRequest request,
                                          const v1::Odometry* odometry) {
  request.set_route_id(route_id_);
  if (odometry != nullptr) *request.mutable_odometry() = *odometry;
  request.set_top_k(top_k_);
  request.set_samples(samples_);
  {
    std::unique_lock<std::mutex> lock(mutex_);
    changed_.wait(lock, [&] {
      return stream_ended_ || sent_ - arrived_ < static_cast<uint64_t>(window_);
    });
    if (writes_done_) return absl::FailedPreconditionError("LocalizeSession: Send after Finish");
    if (stream_ended_) {
      return stream_status_.ok() ? absl::AbortedError("LocalizeStream ended by the server")
                                 : stream_status_;
    }
    send_times_.push_back(std::chrono::steady_clock::now());
    send_bytes_.push_back(request.ByteSizeLong());
    ++sent_;
  }
  if (!stream_->Write(request)) {
    // The stream is broken; the reader will see the status. Wait for it.
    std::unique_lock<std::mutex> lock(mutex_);
    changed_.wait(lock, [&] { return stream_ended_; });
    return stream_status_.ok() ? absl::AbortedError("LocalizeStream closed") : stream_status_;
  }
  return absl::OkStatus();
}

absl::StatusOr<LocalizeResult> LocalizeSession::Receive() {
  std::unique_lock<std::mutex> lock(mutex_);
  changed_.wait(lock, [&] {
    return !arrived_results_.empty() || stream_ended_ || (writes_done_ && received_ == sent_);
  });
  if (!arrived_results_.empty()) {
    LocalizeResult result = std::move(arrived_results_.front());
    arrived_results_.pop_front();
    ++received_;
    return result;
  }
  if (!stream_status_.ok()) return stream_status_;
  return absl::OutOfRangeError("LocalizeSession: no more results");
}

uint64_t LocalizeSession::pending() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return sent_ - received_;
}

absl::Status LocalizeSession::Finish() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (writes_done_) return stream_status_;
    writes_done_ = true;
  }
  stream_->WritesDone();
  if (reader_.joinable()) reader_.join();
  std::lock_guard<std::mutex> lock(mutex_);
  changed_.notify_all();
  return stream_status_;
}

}  // namespace radarplace::client
