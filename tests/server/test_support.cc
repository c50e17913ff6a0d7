#include "tests/server/test_support.h"

#include <gtest/gtest.h>
#include <stdlib.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <random>

#include "spdlog/spdlog.h"
#include "tests/common/free_port.h"

namespace radarplace::server::testing {

v1::PolarScan MakePolarScan(int place, int64_t timestamp_us, int noise, uint64_t noise_seed) {
  v1::PolarScan scan;
  scan.set_timestamp_us(timestamp_us);
  scan.set_num_azimuths(kTestAzimuths);
  scan.set_num_bins(kTestBins);
  scan.set_range_resolution_m(kTestResolution);
  std::string power(static_cast<size_t>(kTestAzimuths) * kTestBins, '\0');
  std::mt19937 rng(static_cast<uint32_t>(place) * 7919u + 17u);
  std::uniform_int_distribution<int> azimuth(0, kTestAzimuths - 1);
  std::uniform_int_distribution<int> bin(10, kTestBins - 10);
  for (int blob = 0; blob < 12; ++blob) {
    int a0 = azimuth(rng);
    int b0 = bin(rng);
    for (int da = -2; da <= 2; ++da) {
      int a = (a0 + da + kTestAzimuths) % kTestAzimuths;
      for (int db = -6; db <= 6; ++db) {
        power[static_cast<size_t>(a) * kTestBins + b0 + db] = static_cast<char>(230);
      }
    }
  }
  if (noise > 0) {
    std::mt19937 speckle(static_cast<uint32_t>(noise_seed) + 99u);
    std::uniform_int_distribution<int> amount(0, noise);
    for (char& p : power) {
      int v = static_cast<uint8_t>(p) + amount(speckle);
      p = static_cast<char>(std::min(255, v));
    }
  }
  scan.set_power(power);
  return scan;
}

v1::Scan MakeScan(int place, int64_t timestamp_us, int noise, uint64_t noise_seed) {
  v1::Scan scan;
  *scan.mutable_polar() = MakePolarScan(place, timestamp_us, noise, noise_seed);
  return scan;
}

int64_t PlaceTime(int i) { return 1'600'000'000'000'000 + static_cast<int64_t>(i) * 1'000'000; }

int FreePort() { return radarplace::testing_util::FreeLoopbackPort(); }

std::string MakeTempDir(const std::string& prefix) {
  std::string pattern = ::testing::TempDir() + "/" + prefix + "-XXXXXX";
  char* made = mkdtemp(pattern.data());
  EXPECT_NE(made, nullptr);
  return pattern;
}

TeachRun RandomTeachRun(const std::string& run_name, int n, uint32_t seed, int dim,
                        const std::string& model_id) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> g;
  TeachRun run;
  run.header.set_route_id("r");
  run.header.set_run_name(run_name);
  run.model_id = model_id;
  run.dim = dim;
  for (int i = 0; i < n; ++i) {
    place::Place p;
    p.mean.resize(dim);
    double nn = 0;
    for (float& v : p.mean) {
      v = g(rng);
      nn += double(v) * v;
    }
    for (float& v : p.mean) v /= static_cast<float>(std::sqrt(nn));
    p.variance.assign(dim, 0.002f);
    p.timestamp_us = 1000 + int64_t(i) * 250'000;
    p.pose.x = i;
    p.run = run_name;
    run.places.push_back(std::move(p));
  }
  return run;
}

std::unique_ptr<TestServer> TestServer::Start() {
  TestServerOptions defaults;
  return Start(defaults);
}

std::unique_ptr<TestServer> TestServer::Start(const TestServerOptions& options) {
  auto t = std::make_unique<TestServer>();
  t->embedder_ = std::make_shared<FakeEmbedder>(options.embedder);
  t->data_dir_ = options.data_dir.empty() ? MakeTempDir("routes") : options.data_dir;
  ServerOptions o;
  o.listen_address = options.listen_address;
  o.embedding_service = options.embedding_service;
  o.map_service = options.map_service;
  if (options.embedding_target.empty() || options.embedding_service) o.embedder = t->embedder_;
  o.embedding_target = options.embedding_target;
  o.data_dir = t->data_dir_;
  o.tokens_file = options.tokens_file;
  o.batching = options.batching;
  o.metrics_address = options.metrics_address;
  o.scan_context_rerank = options.scan_context_rerank;
  o.calibration_exclusion_us = options.calibration_exclusion_us;
  o.default_thresholds = options.thresholds;
  auto server = StartServer(std::move(o));
  EXPECT_TRUE(server.ok()) << server.status();
  if (!server.ok()) return nullptr;
  t->server_ = std::move(*server);
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(16 << 20);
  args.SetMaxSendMessageSize(16 << 20);
  t->channel_ = grpc::CreateCustomChannel(t->server_->target(), grpc::InsecureChannelCredentials(), args);
  t->map_ = v1::MapService::NewStub(t->channel_);
  t->embedding_ = v1::EmbeddingService::NewStub(t->channel_);
  return t;
}

TestServer::~TestServer() { Stop(); }

void TestServer::Stop() {
  if (server_) server_->Shutdown(absl::Seconds(2));
}

std::unique_ptr<grpc::ClientContext> Context(const std::string& token) {
  auto context = std::make_unique<grpc::ClientContext>();
  context->set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(30));
  if (!token.empty()) context->AddMetadata("authorization", "Bearer " + token);
  return context;
}

grpc::Status UploadScans(v1::MapService::Stub& stub, const UploadSpec& spec,
                         v1::UploadTeachRunResponse* response) {
  v1::UploadTeachRunResponse ignored;
  auto context = Context(spec.token);
  auto writer = stub.UploadTeachRun(context.get(), response ? response : &ignored);
  v1::UploadTeachRunRequest header;
  header.mutable_header()->set_route_id(spec.route_id);
  header.mutable_header()->set_run_name(spec.run_name);
  header.mutable_header()->set_replace(spec.replace);
  header.mutable_header()->set_calibrate(spec.calibrate);
  *header.mutable_header()->mutable_thresholds() = spec.thresholds;
  writer->Write(header);
  for (int i = spec.first_place; i < spec.first_place + spec.num_places; ++i) {
    v1::UploadTeachRunRequest message;
    v1::TeachPlace* place = message.mutable_place();
    place->mutable_pose()->set_x_m(10.0 * i);
    place->mutable_pose()->set_y_m(-2.0 * i);
    place->mutable_pose()->set_yaw_rad(0.01 * i);
    *place->mutable_scan() = MakeScan(i, PlaceTime(i));
    if (!writer->Write(message)) break;
  }
  writer->WritesDone();
  return writer->Finish();
}

v1::LocalizeRequest LocalizeScanRequest(const std::string& route_id, int place, int noise,
                                        uint32_t top_k) {
  v1::LocalizeRequest request;
  request.set_route_id(route_id);
  *request.mutable_scan() = MakeScan(place, PlaceTime(place) + 500, noise, place + 1000);
  request.set_top_k(top_k);
  return request;
}

}  // namespace radarplace::server::testing

namespace {
// Tests start dozens of servers; their start-up lines would drown the test output.
const bool kQuietLogs = [] {
  spdlog::set_level(spdlog::level::err);
  return true;
}();
}  // namespace
