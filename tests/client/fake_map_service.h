// A scriptable in-test MapService/EmbeddingService for the client library's tests:
// checks the bearer token, fails the first N calls with UNAVAILABLE when asked,
// answers LocalizeStream with a delay and records how many requests it has read but
// not yet answered (to check the client's flow-control window).
#pragma once

#include <atomic>
#include <chrono>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "grpcpp/grpcpp.h"
#include "radarplace/v1/embedding.grpc.pb.h"
#include "radarplace/v1/map.grpc.pb.h"

namespace radarplace::client::testing {

class FakeMapService final : public v1::MapService::Service,
                             public v1::EmbeddingService::Service {
 public:
  std::string token;                    // required "Bearer <token>" when non-empty
  std::atomic<int> fail_unavailable{0};  // next calls that answer UNAVAILABLE
  std::atomic<int> calls{0};
  std::atomic<int> stream_delay_ms{0};
  std::atomic<int> max_outstanding{0};  // LocalizeStream: read − answered, highest seen
  std::mutex mutex;
  std::vector<std::string> routes{"known"};
  std::vector<v1::UploadTeachRunRequest> uploaded;  // last upload's messages

  grpc::Status Check(grpc::ServerContext* context) {
    ++calls;
    if (fail_unavailable.load() > 0) {
      --fail_unavailable;
      return grpc::Status(grpc::StatusCode::UNAVAILABLE, "scripted outage");
    }
    if (!token.empty()) {
      auto it = context->client_metadata().find("authorization");
      if (it == context->client_metadata().end() ||
          std::string(it->second.data(), it->second.size()) != "Bearer " + token) {
        return grpc::Status(grpc::StatusCode::UNAUTHENTICATED, "missing or unknown bearer token");
      }
    }
    return grpc::Status::OK;
  }
  bool Known(const std::string& route) {
    std::lock_guard<std::mutex> lock(mutex);
    for (const auto& r : routes) if (r == route) return true;
    return false;
  }

  grpc::Status GetModelInfo(grpc::ServerContext* context, const v1::GetModelInfoRequest*,
                            v1::ModelInfo* info) override {
    if (auto s = Check(context); !s.ok()) return s;
    info->set_model_id("fake");
    info->set_width(32);
    info->set_metres_per_pixel(1.0);
    info->set_dim(8);
    info->set_bins_needed_oxford(526);
    return grpc::Status::OK;
  }
  grpc::Status ListRoutes(grpc::ServerContext* context, const v1::ListRoutesRequest*,
                          v1::ListRoutesResponse* response) override {
    if (auto s = Check(context); !s.ok()) return s;
    std::lock_guard<std::mutex> lock(mutex);
    for (const auto& r : routes) response->add_routes()->set_route_id(r);
    return grpc::Status::OK;
  }
  grpc::Status GetRoute(grpc::ServerContext* context, const v1::GetRouteRequest* request,
                        v1::RouteInfo* info) override {
    if (auto s = Check(context); !s.ok()) return s;
    if (!Known(request->route_id())) {
      return grpc::Status(grpc::StatusCode::NOT_FOUND, "route '" + request->route_id() + "' not found");
    }
    info->set_route_id(request->route_id());
    return grpc::Status::OK;
  }
  grpc::Status LocalizeScan(grpc::ServerContext* context, const v1::LocalizeRequest* request,
                            v1::LocalizeResponse* response) override {
    if (auto s = Check(context); !s.ok()) return s;
    if (!Known(request->route_id())) return grpc::Status(grpc::StatusCode::NOT_FOUND, "no route");
    response->set_route_id(request->route_id());
    response->set_query_timestamp_us(request->scan().polar().timestamp_us());
    return grpc::Status::OK;
  }
  grpc::Status LocalizeStream(
      grpc::ServerContext* context,
      grpc::ServerReaderWriter<v1::LocalizeResponse, v1::LocalizeRequest>* stream) override {
    if (auto s = Check(context); !s.ok()) return s;
    // Read on this thread, answer on another after a delay, so requests can pile up
    // unless the client holds them back.
    std::mutex m;
    std::vector<v1::LocalizeRequest> queue;
    std::atomic<bool> reading{true};
    std::atomic<int> outstanding{0};
    std::thread writer([&] {
      uint64_t sequence = 0;
      while (true) {
        v1::LocalizeRequest next;
        {
          std::lock_guard<std::mutex> lock(m);
          if (queue.empty()) {
            if (!reading) return;
            next.Clear();
          } else {
            next = queue.front();
            queue.erase(queue.begin());
          }
        }
        if (next.route_id().empty()) {
          std::this_thread::sleep_for(std::chrono::milliseconds(1));
          continue;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(stream_delay_ms.load()));
        v1::LocalizeResponse response;
        response.set_route_id(next.route_id());
        response.set_query_timestamp_us(next.scan().polar().timestamp_us());
        response.set_sequence(sequence++);
        --outstanding;
        stream->Write(response);
      }
    });
    v1::LocalizeRequest request;
    while (stream->Read(&request)) {
      int now = ++outstanding;
      int seen = max_outstanding.load();
      while (now > seen && !max_outstanding.compare_exchange_weak(seen, now)) {}
      std::lock_guard<std::mutex> lock(m);
      queue.push_back(request);
    }
    reading = false;
    writer.join();
    return grpc::Status::OK;
  }
  grpc::Status UploadTeachRun(grpc::ServerContext* context,
                              grpc::ServerReader<v1::UploadTeachRunRequest>* reader,
                              v1::UploadTeachRunResponse* response) override {
    if (auto s = Check(context); !s.ok()) return s;
    std::vector<v1::UploadTeachRunRequest> received;
    v1::UploadTeachRunRequest request;
    while (reader->Read(&request)) received.push_back(request);
    if (received.empty() || !received[0].has_header()) {
      return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, "header first");
    }
    std::lock_guard<std::mutex> lock(mutex);
    routes.push_back(received[0].header().route_id());
    response->set_places_added(received.size() - 1);
    response->mutable_route()->set_route_id(received[0].header().route_id());
    uploaded = std::move(received);
    return grpc::Status::OK;
  }
};

// Serves a FakeMapService on 127.0.0.1:`port` (0 = any free port).
class FakeServer {
 public:
  explicit FakeServer(int port = 0) {
    grpc::ServerBuilder builder;
    builder.AddListeningPort("127.0.0.1:" + std::to_string(port),
                             grpc::InsecureServerCredentials(), &port_);
    builder.RegisterService(static_cast<v1::MapService::Service*>(&service));
    builder.RegisterService(static_cast<v1::EmbeddingService::Service*>(&service));
    server_ = builder.BuildAndStart();
  }
  ~FakeServer() { server_->Shutdown(std::chrono::system_clock::now()); }
  std::string target() const { return "127.0.0.1:" + std::to_string(port_); }
  int port() const { return port_; }
  FakeMapService service;

 private:
  int port_ = 0;
  std::unique_ptr<grpc::Server> server_;
};

// A port that was free a moment ago (bound and released).
int PickFreePort();

}  // namespace radarplace::client::testing
