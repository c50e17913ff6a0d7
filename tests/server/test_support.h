// Shared fixtures for the server tests: synthetic polar scans, an in-process server
// with the fake embedder on a loopback port chosen by the OS, stubs, and uploads.
#pragma once

#include <grpcpp/grpcpp.h>

#include <memory>
#include <string>
#include <vector>

#include "radarplace/v1/embedding.grpc.pb.h"
#include "radarplace/v1/map.grpc.pb.h"
#include "server/route_store.h"
#include "server/server.h"
#include "server/testing/fake_embedder.h"

namespace radarplace::server::testing {

// Geometry of the test scans: 64 azimuths × 200 bins at 0.5 m (covers the fake model's
// 64 px × 2 m image), ~12.8 kB each.
inline constexpr int kTestAzimuths = 64;
inline constexpr int kTestBins = 200;
inline constexpr double kTestResolution = 0.5;

// A scan whose content is a deterministic function of `place` (bright blobs at
// pseudo-random ranges and bearings); `noise` > 0 adds seeded speckle of that amplitude.
v1::PolarScan MakePolarScan(int place, int64_t timestamp_us, int noise = 0, uint64_t noise_seed = 0);
v1::Scan MakeScan(int place, int64_t timestamp_us, int noise = 0, uint64_t noise_seed = 0);
// Timestamp of place i of a test run: 1 s apart.
int64_t PlaceTime(int i);

// A fresh directory under the test temp dir.
std::string MakeTempDir(const std::string& prefix);

// A teach run of `n` random unit-mean families (variances 0.002) for route "r", places a
// quarter second apart, for route-store tests that need no scans.
TeachRun RandomTeachRun(const std::string& run_name, int n, uint32_t seed, int dim,
                        const std::string& model_id = "m1");

// A loopback TCP port the OS just reported free (bound to port 0, then released), for a
// child process or an HTTP listener that must be told its port in advance.
int FreePort();

struct TestServerOptions {
  FakeEmbedderOptions embedder;
  std::string data_dir;  // empty: a fresh temp dir
  std::string tokens_file;
  std::string listen_address = "127.0.0.1:0";
  bool embedding_service = true;
  bool map_service = true;
  std::string embedding_target;
  BatchingOptions batching;
  std::string metrics_address;
  int64_t calibration_exclusion_us = 2'500'000;
  DefaultThresholds thresholds;
  ScanContextRerank scan_context_rerank = ServerOptions().scan_context_rerank;
};

// An in-process server plus stubs to it.
class TestServer {
 public:
  static std::unique_ptr<TestServer> Start();
  static std::unique_ptr<TestServer> Start(const TestServerOptions& options);
  ~TestServer();

  Server& server() { return *server_; }
  FakeEmbedder& embedder() { return *embedder_; }
  std::shared_ptr<FakeEmbedder> embedder_ptr() { return embedder_; }
  const std::string& data_dir() const { return data_dir_; }
  std::string target() const { return server_->target(); }
  v1::MapService::Stub& map() { return *map_; }
  v1::EmbeddingService::Stub& embedding() { return *embedding_; }
  std::shared_ptr<grpc::Channel> channel() { return channel_; }
  void Stop();

 private:
  std::shared_ptr<FakeEmbedder> embedder_;
  std::string data_dir_;
  std::unique_ptr<Server> server_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::MapService::Stub> map_;
  std::unique_ptr<v1::EmbeddingService::Stub> embedding_;
};

// A client context with a 30 s deadline and, when non-empty, a bearer token.
std::unique_ptr<grpc::ClientContext> Context(const std::string& token = "");

struct UploadSpec {
  std::string route_id = "route-a";
  std::string run_name = "run-1";
  int first_place = 0;
  int num_places = 20;
  bool replace = false;
  bool calibrate = false;
  v1::AcceptanceThresholds thresholds;
  std::string token;
};
// Uploads places first_place.. as polar scans with poses (x = 10·i). Returns the status.
grpc::Status UploadScans(v1::MapService::Stub& stub, const UploadSpec& spec,
                         v1::UploadTeachRunResponse* response = nullptr);

v1::LocalizeRequest LocalizeScanRequest(const std::string& route_id, int place, int noise = 0,
                                        uint32_t top_k = 3);

}  // namespace radarplace::server::testing
