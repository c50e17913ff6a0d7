// Health (grpc.health.v1), Prometheus /metrics, deadlines, overload and graceful shutdown.
#include <arpa/inet.h>
#include <grpcpp/generic/generic_stub.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <sys/stat.h>

#include <filesystem>
#include <fstream>
#include <future>
#include <iterator>
#include <thread>

#include "tests/server/test_support.h"

namespace radarplace::server::testing {
namespace {

// grpc.health.v1.Health/Check through the generic stub (the health messages are tiny:
// request field 1 = service name; response field 1 = status, 1 SERVING, 2 NOT_SERVING).
int HealthStatus(grpc::Channel* channel, const std::string& service) {
  std::string request;
  if (!service.empty()) {
    request.push_back(0x0a);
    request.push_back(static_cast<char>(service.size()));
    request += service;
  }
  grpc::Slice slice(request);
  grpc::ByteBuffer buffer(&slice, 1);
  grpc::GenericStub stub(channel->shared_from_this());
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(5));
  grpc::CompletionQueue cq;
  auto call = stub.PrepareUnaryCall(&context, "/grpc.health.v1.Health/Check", buffer, &cq);
  call->StartCall();
  grpc::ByteBuffer response;
  grpc::Status status;
  call->Finish(&response, &status, reinterpret_cast<void*>(1));
  void* tag = nullptr;
  bool ok = false;
  cq.Next(&tag, &ok);
  if (!status.ok()) return -static_cast<int>(status.error_code());
  std::vector<grpc::Slice> slices;
  (void)response.Dump(&slices);
  std::string bytes;
  for (const auto& s : slices) bytes.append(reinterpret_cast<const char*>(s.begin()), s.size());
  return bytes.size() >= 2 && bytes[0] == 0x08 ? bytes[1] : 0;
}

std::string HttpGet(int port, const std::string& path) {
  int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(static_cast<uint16_t>(port));
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (connect(fd, reinterpret_cast<sockaddr*>(&address), sizeof(address)) != 0) {
    close(fd);
    return "";
  }
  std::string request = "GET " + path + " HTTP/1.0\r\nHost: localhost\r\n\r\n";
  (void)!write(fd, request.data(), request.size());
  std::string reply;
  char chunk[4096];
  ssize_t n;
  while ((n = read(fd, chunk, sizeof(chunk))) > 0) reply.append(chunk, static_cast<size_t>(n));
  close(fd);
  return reply;
}

TEST(HealthMetricsTest, HealthIsServingForBothServices) {
  auto t = TestServer::Start();
  ASSERT_NE(t, nullptr);
  EXPECT_EQ(HealthStatus(t->channel().get(), ""), 1);
  EXPECT_EQ(HealthStatus(t->channel().get(), "radarplace.v1.MapService"), 1);
  EXPECT_EQ(HealthStatus(t->channel().get(), "radarplace.v1.EmbeddingService"), 1);
  EXPECT_EQ(HealthStatus(t->channel().get(), "no.such.Service"),
            -static_cast<int>(grpc::StatusCode::NOT_FOUND));
}

// A route whose index file is a FIFO holds the server in its loading phase until the
// test writes the index into it: health must say NOT_SERVING (and calls UNAVAILABLE)
// while the port is already bound, then SERVING.
TEST(HealthMetricsTest, NotServingUntilTheRoutesAreLoaded) {
  // A genuine route, to copy its files.
  std::string source = MakeTempDir("source");
  {
    TestServerOptions options;
    options.data_dir = source;
    auto t = TestServer::Start(options);
    ASSERT_NE(t, nullptr);
    ASSERT_TRUE(UploadScans(t->map(), {}).ok());
  }
  std::string index_bytes, manifest;
  {
    std::ifstream index(source + "/routes/route-a/v00000001/index.bin", std::ios::binary);
    index_bytes.assign(std::istreambuf_iterator<char>(index), {});
    std::ifstream m(source + "/routes/route-a/v00000001/manifest.json");
    manifest.assign(std::istreambuf_iterator<char>(m), {});
  }
  ASSERT_FALSE(index_bytes.empty());
  std::string data_dir = MakeTempDir("slow");
  std::filesystem::create_directories(data_dir + "/routes/route-a/v00000001");
  std::ofstream(data_dir + "/routes/route-a/CURRENT") << "v00000001\n";
  std::ofstream(data_dir + "/routes/route-a/v00000001/manifest.json") << manifest;
  const std::string fifo = data_dir + "/routes/route-a/v00000001/index.bin";
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);

  ServerOptions options;
  const int port = FreePort();
  options.listen_address = "127.0.0.1:" + std::to_string(port);
  const int metrics_port = FreePort();
  options.metrics_address = "127.0.0.1:" + std::to_string(metrics_port);
  options.embedder = std::make_shared<FakeEmbedder>();
  options.data_dir = data_dir;
  auto starting = std::async(std::launch::async, [&] { return StartServer(options); });
  auto channel = grpc::CreateChannel(options.listen_address, grpc::InsecureChannelCredentials());
  ASSERT_TRUE(channel->WaitForConnected(std::chrono::system_clock::now() + std::chrono::seconds(10)));
  // gRPC's default health service starts with "" SERVING; the server marks everything
  // NOT_SERVING right after binding (microseconds later; wait for that first).
  for (int i = 0; i < 100 && HealthStatus(channel.get(), "radarplace.v1.MapService") < 0; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  EXPECT_EQ(HealthStatus(channel.get(), "radarplace.v1.MapService"), 2);
  EXPECT_EQ(HealthStatus(channel.get(), ""), 2);
  auto map = v1::MapService::NewStub(channel);
  v1::ListRoutesResponse listed;
  EXPECT_EQ(map->ListRoutes(Context().get(), {}, &listed).error_code(), grpc::StatusCode::UNAVAILABLE);
  // /metrics is up during the load and says what health says (alerts read it).
  EXPECT_NE(HttpGet(metrics_port, "/metrics").find("\nradarplace_serving 0\n"), std::string::npos);

  {  // Let the load finish.
    std::ofstream writer(fifo, std::ios::binary);
    writer << index_bytes;
  }
  auto server = starting.get();
  ASSERT_TRUE(server.ok()) << server.status();
  EXPECT_EQ(HealthStatus(channel.get(), ""), 1);
  ASSERT_TRUE(map->ListRoutes(Context().get(), {}, &listed).ok());
  ASSERT_EQ(listed.routes_size(), 1);
  EXPECT_EQ(listed.routes(0).num_places(), 20u) << listed.DebugString();
  EXPECT_NE(HttpGet(metrics_port, "/metrics").find("\nradarplace_serving 1\n"), std::string::npos);
  (*server)->Shutdown();
}

TEST(HealthMetricsTest, MetricsCountCallsByMethodAndCode) {
  TestServerOptions options;
  options.metrics_address = "127.0.0.1:0";
  auto t = TestServer::Start(options);
  ASSERT_NE(t, nullptr);
  ASSERT_GT(t->server().metrics_port(), 0);
  ASSERT_TRUE(UploadScans(t->map(), {}).ok());
  v1::LocalizeResponse answer;
  ASSERT_TRUE(t->map().LocalizeScan(Context().get(), LocalizeScanRequest("route-a", 1), &answer).ok());
  ASSERT_TRUE(t->map().LocalizeScan(Context().get(), LocalizeScanRequest("route-a", 2), &answer).ok());
  EXPECT_FALSE(t->map().LocalizeScan(Context().get(), LocalizeScanRequest("nowhere", 2), &answer).ok());
  std::string page = HttpGet(t->server().metrics_port(), "/metrics");
  EXPECT_NE(page.find("radarplace_requests_total{code=\"OK\",method=\"MapService/LocalizeScan\"} 2"),
            std::string::npos)
      << page;
  EXPECT_NE(page.find("radarplace_requests_total{code=\"NOT_FOUND\",method=\"MapService/LocalizeScan\"} 1"),
            std::string::npos);
  EXPECT_NE(page.find("radarplace_request_seconds_bucket{method=\"MapService/LocalizeScan\""),
            std::string::npos);
  EXPECT_NE(page.find("radarplace_routes 1"), std::string::npos);
  EXPECT_NE(page.find("radarplace_places 20"), std::string::npos);
  EXPECT_NE(page.find("radarplace_embed_batch_images_count"), std::string::npos);
  EXPECT_NE(page.find("radarplace_embed_queue_images"), std::string::npos);
}

// The value of one sample line ("name{labels} value") of a /metrics page; -1 if absent.
double Sample(const std::string& page, const std::string& series) {
  const std::string prefix = "\n" + series + " ";
  const size_t at = page.find(prefix);
  if (at == std::string::npos) return -1;
  return std::stod(page.substr(at + prefix.size()));
}

// What the dashboard's acceptance panel and stream panel read: answered queries by
// acceptance (a failed call counts for neither), and the streams open right now.
TEST(HealthMetricsTest, MetricsCountAcceptanceAndOpenStreams) {
  TestServerOptions options;
  options.metrics_address = "127.0.0.1:0";
  auto t = TestServer::Start(options);
  ASSERT_NE(t, nullptr);
  const int port = t->server().metrics_port();
  std::string page = HttpGet(port, "/metrics");
  EXPECT_EQ(Sample(page, "radarplace_serving"), 1) << page;
  // Defined before the first query, so an acceptance ratio has a denominator at once.
  EXPECT_EQ(Sample(page, "radarplace_localizations_total{accepted=\"true\"}"), 0);
  EXPECT_EQ(Sample(page, "radarplace_localizations_total{accepted=\"false\"}"), 0);
  EXPECT_EQ(Sample(page, "radarplace_localize_streams"), 0);

  ASSERT_TRUE(UploadScans(t->map(), {}).ok());
  UploadSpec strict;  // a query's uncertainty is > 0, so nothing passes this route's limit
  strict.route_id = "route-strict";
  strict.thresholds.set_max_uncertainty(1e-12);
  ASSERT_TRUE(UploadScans(t->map(), strict).ok());
  v1::LocalizeResponse answer;
  for (int place : {1, 2}) {
    ASSERT_TRUE(t->map().LocalizeScan(Context().get(), LocalizeScanRequest("route-a", place), &answer).ok());
    EXPECT_TRUE(answer.accepted());
  }
  ASSERT_TRUE(t->map().LocalizeScan(Context().get(), LocalizeScanRequest("route-strict", 3), &answer).ok());
  EXPECT_FALSE(answer.accepted()) << answer.reason();
  EXPECT_FALSE(t->map().LocalizeScan(Context().get(), LocalizeScanRequest("nowhere", 2), &answer).ok());

  auto context = Context();
  auto stream = t->map().LocalizeStream(context.get());
  ASSERT_TRUE(stream->Write(LocalizeScanRequest("route-a", 4)));
  ASSERT_TRUE(stream->Read(&answer));  // the stream is open on the server now
  page = HttpGet(port, "/metrics");
  EXPECT_EQ(Sample(page, "radarplace_localize_streams"), 1) << page;
  stream->WritesDone();
  EXPECT_TRUE(stream->Finish().ok());
  page = HttpGet(port, "/metrics");
  EXPECT_EQ(Sample(page, "radarplace_localize_streams"), 0) << page;
  EXPECT_EQ(Sample(page, "radarplace_localizations_total{accepted=\"true\"}"), 3) << page;
  EXPECT_EQ(Sample(page, "radarplace_localizations_total{accepted=\"false\"}"), 1) << page;
}

TEST(HealthMetricsTest, ConcurrentEmbedsShareNetworkCalls) {
  TestServerOptions options;
  options.embedder.call_latency_us = 30'000;
  options.batching.max_batch = 8;
  options.batching.max_queue_delay_us = 20'000;
  options.map_service = false;
  auto t = TestServer::Start(options);
  ASSERT_NE(t, nullptr);
  std::vector<std::thread> clients;
  std::atomic<int> ok{0};
  for (int c = 0; c < 8; ++c) {
    clients.emplace_back([&, c] {
      v1::EmbedRequest request;
      *request.add_scans() = MakeScan(c, c);
      v1::EmbedResponse response;
      if (t->embedding().Embed(Context().get(), request, &response).ok()) ++ok;
    });
  }
  for (auto& c : clients) c.join();
  EXPECT_EQ(ok.load(), 8);
  EXPECT_GT(t->embedder().max_batch_seen(), 1);
  EXPECT_LT(t->embedder().calls(), 8);
}

TEST(HealthMetricsTest, FullQueueIsRefusedAndDeadlinesAreHonoured) {
  TestServerOptions options;
  options.embedder.call_latency_us = 300'000;
  options.batching.max_batch = 1;
  options.batching.max_queue = 2;
  options.map_service = false;
  auto t = TestServer::Start(options);
  ASSERT_NE(t, nullptr);
  std::vector<std::future<grpc::StatusCode>> calls;
  for (int c = 0; c < 6; ++c) {
    calls.push_back(std::async(std::launch::async, [&, c] {
      v1::EmbedRequest request;
      *request.add_scans() = MakeScan(c, c);
      v1::EmbedResponse response;
      return t->embedding().Embed(Context().get(), request, &response).error_code();
    }));
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  int exhausted = 0, succeeded = 0;
  for (auto& call : calls) {
    grpc::StatusCode code = call.get();
    exhausted += code == grpc::StatusCode::RESOURCE_EXHAUSTED;
    succeeded += code == grpc::StatusCode::OK;
  }
  EXPECT_GE(exhausted, 1);
  EXPECT_GE(succeeded, 2);

  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::milliseconds(100));
  v1::EmbedRequest request;
  *request.add_scans() = MakeScan(1, 1);
  v1::EmbedResponse response;
  auto start = std::chrono::steady_clock::now();
  EXPECT_EQ(t->embedding().Embed(&context, request, &response).error_code(),
            grpc::StatusCode::DEADLINE_EXCEEDED);
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::milliseconds(290));
}

TEST(HealthMetricsTest, ShutdownFinishesInFlightCallsAndRefusesNewOnes) {
  TestServerOptions options;
  options.embedder.call_latency_us = 300'000;
  options.map_service = false;
  auto t = TestServer::Start(options);
  ASSERT_NE(t, nullptr);
  auto in_flight = std::async(std::launch::async, [&] {
    v1::EmbedRequest request;
    *request.add_scans() = MakeScan(1, 1);
    v1::EmbedResponse response;
    grpc::Status s = t->embedding().Embed(Context().get(), request, &response);
    return s.ok() && response.embeddings_size() == 1;
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  std::thread stopper([&] { t->server().Shutdown(absl::Seconds(5)); });
  EXPECT_TRUE(in_flight.get());
  stopper.join();
  v1::ModelInfo info;
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(2));
  EXPECT_EQ(t->embedding().GetModelInfo(&context, {}, &info).error_code(), grpc::StatusCode::UNAVAILABLE);
}

}  // namespace
}  // namespace radarplace::server::testing
