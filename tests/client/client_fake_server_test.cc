// The client library against a scripted server: tokens, retries and their limits,
// an unreachable server, in-order streaming with a bounded window, streamed uploads.
#include <gtest/gtest.h>

#include <chrono>
#include <future>
#include <thread>

#include "client/radarplace_client.h"
#include "tests/client/fake_map_service.h"

namespace radarplace::client {
namespace {

using testing::FakeServer;
using testing::PickFreePort;

std::unique_ptr<RadarplaceClient> MakeClient(const std::vector<std::string>& targets,
                                             const std::string& token = "",
                                             int attempts = 5, double deadline_s = 5) {
  ClientOptions options;
  options.map_targets = targets;
  options.connection.token = token;
  options.connection.deadline_s = deadline_s;
  options.connection.retry.max_attempts = attempts;
  options.connection.retry.initial_backoff_s = 0.05;
  options.connection.retry.max_backoff_s = 0.4;
  auto client = RadarplaceClient::Create(options);
  EXPECT_TRUE(client.ok()) << client.status();
  return std::move(*client);
}

v1::Scan TinyScan(int64_t timestamp_us) {
  v1::Scan scan;
  auto* polar = scan.mutable_polar();
  polar->set_timestamp_us(timestamp_us);
  polar->set_num_azimuths(4);
  polar->set_num_bins(8);
  polar->set_range_resolution_m(0.0432);
  polar->set_power(std::string(32, '\x10'));
  return scan;
}

TEST(ClientFakeServerTest, SendsBearerTokenAndReportsWrongToken) {
  FakeServer server;
  server.service.token = "s3cret";
  auto good = MakeClient({server.target()}, "s3cret");
  EXPECT_TRUE(good->GetRoute("known").ok());
  auto bad = MakeClient({server.target()}, "wrong");
  auto status = bad->GetRoute("known").status();
  EXPECT_EQ(status.code(), absl::StatusCode::kUnauthenticated);
  EXPECT_NE(status.message().find(server.target()), std::string::npos) << status;
  EXPECT_EQ(MakeClient({server.target()})->ListRoutes().failures.size(), 1u);
}

TEST(ClientFakeServerTest, UnknownRouteIsNotFoundAndNotRetried) {
  FakeServer server;
  auto client = MakeClient({server.target()});
  const int before = server.service.calls;
  auto status = client->GetRoute("nope").status();
  EXPECT_EQ(status.code(), absl::StatusCode::kNotFound);
  EXPECT_NE(status.message().find("'nope'"), std::string::npos) << status;
  EXPECT_EQ(server.service.calls - before, 1);
}

TEST(ClientFakeServerTest, RetriesUnavailableWithBackoffThenSucceeds) {
  FakeServer server;
  server.service.fail_unavailable = 3;
  auto client = MakeClient({server.target()}, "", /*attempts=*/5);
  const auto start = std::chrono::steady_clock::now();
  EXPECT_TRUE(client->GetRoute("known").ok());
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_EQ(server.service.calls, 4);
  // Sleeps 0.05, 0.1, 0.2 (±20 %) before attempts 2..4.
  EXPECT_GT(s, 0.8 * 0.35);
  EXPECT_DOUBLE_EQ(Connection::BackoffSeconds(RetryPolicy{5, 0.05, 0.4, 2.0, 0}, 4), 0.2);
  EXPECT_DOUBLE_EQ(Connection::BackoffSeconds(RetryPolicy{9, 0.05, 0.4, 2.0, 0}, 8), 0.4);
}

TEST(ClientFakeServerTest, GivesUpAfterTheAttemptsAndSaysSo) {
  FakeServer server;
  server.service.fail_unavailable = 10;
  auto client = MakeClient({server.target()}, "", /*attempts=*/3);
  auto status = client->GetRoute("known").status();
  EXPECT_EQ(status.code(), absl::StatusCode::kUnavailable);
  EXPECT_NE(status.message().find("after 3 attempts"), std::string::npos) << status;
  EXPECT_EQ(server.service.calls, 3);
}

TEST(ClientFakeServerTest, UnreachableServerIsUnavailable) {
  const int port = PickFreePort();
  auto client = MakeClient({"127.0.0.1:" + std::to_string(port)}, "", /*attempts=*/2, 2);
  auto status = client->ListRoutes();
  ASSERT_EQ(status.failures.size(), 1u);
  EXPECT_EQ(status.failures[0].code(), absl::StatusCode::kUnavailable) << status.failures[0];
  EXPECT_EQ(client->LocalizeScan([] {
    v1::LocalizeRequest r;
    r.set_route_id("known");
    return r;
  }()).status().code(), absl::StatusCode::kUnavailable);
}

TEST(ClientFakeServerTest, ReachesAServerThatStartsAfterTheFirstAttempt) {
  const int port = PickFreePort();
  auto client = MakeClient({"127.0.0.1:" + std::to_string(port)}, "", /*attempts=*/8, 2);
  auto answer = std::async(std::launch::async, [&] { return client->GetRoute("known"); });
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  FakeServer server(port);
  auto route = answer.get();
  ASSERT_TRUE(route.ok()) << route.status();
  EXPECT_EQ(route->route_id(), "known");
}

TEST(ClientFakeServerTest, StreamReturnsResultsInOrderWithinTheWindow) {
  FakeServer server;
  server.service.stream_delay_ms = 3;
  auto client = MakeClient({server.target()});
  constexpr int kWindow = 3;
  constexpr int kScans = 40;
  auto session = client->OpenLocalizeSession("known", kWindow);
  std::vector<int64_t> order;
  std::thread receiver([&] {
    while (true) {
      auto result = session->Receive();
      if (!result.ok()) {
        EXPECT_EQ(result.status().code(), absl::StatusCode::kOutOfRange) << result.status();
        return;
      }
      EXPECT_EQ(result->sequence, order.size());
      EXPECT_GT(result->latency_s, 0);
      EXPECT_GT(result->request_bytes, 32u);
      order.push_back(result->response.query_timestamp_us());
    }
  });
  for (int i = 0; i < kScans; ++i) ASSERT_TRUE(session->Send(TinyScan(1000 + i)).ok());
  ASSERT_TRUE(session->Finish().ok());
  receiver.join();
  ASSERT_EQ(order.size(), static_cast<size_t>(kScans));
  for (int i = 0; i < kScans; ++i) EXPECT_EQ(order[i], 1000 + i);
  EXPECT_LE(server.service.max_outstanding.load(), kWindow);
  EXPECT_GE(server.service.max_outstanding.load(), 2);  // the window was used
}

TEST(ClientFakeServerTest, StreamToUnreachableServerFailsCleanly) {
  auto client = MakeClient({"127.0.0.1:" + std::to_string(PickFreePort())});
  auto session = client->OpenLocalizeSession("known", 2);
  absl::Status sent = session->Send(TinyScan(1));
  absl::Status finished = session->Finish();
  EXPECT_FALSE(sent.ok() && finished.ok());
  EXPECT_EQ(session->Receive().status().code(), absl::StatusCode::kUnavailable);
}

class CountingSource : public TeachPlaceSource {
 public:
  explicit CountingSource(size_t n) : n_(n) {}
  size_t size() const override { return n_; }
  absl::Status Read(size_t index, v1::TeachPlace* place) override {
    ++reads;
    if (fail_at == static_cast<int>(index)) return absl::DataLossError("scan 3 is corrupt");
    place->mutable_pose()->set_x_m(static_cast<double>(index));
    *place->mutable_scan() = TinyScan(static_cast<int64_t>(index));
    return absl::OkStatus();
  }
  int reads = 0;
  int fail_at = -1;

 private:
  size_t n_;
};

TEST(ClientFakeServerTest, UploadStreamsHeaderThenPlacesAndRetriesFromTheStart) {
  FakeServer server;
  server.service.fail_unavailable = 1;
  auto client = MakeClient({server.target()});
  CountingSource source(12);
  v1::TeachRunHeader header;
  header.set_route_id("new-route");
  header.set_run_name("run-a");
  std::vector<UploadProgress> progress;
  auto response = client->UploadTeachRun(header, source,
                                         [&](const UploadProgress& p) { progress.push_back(p); });
  ASSERT_TRUE(response.ok()) << response.status();
  EXPECT_EQ(response->places_added(), 12u);
  std::lock_guard<std::mutex> lock(server.service.mutex);
  ASSERT_EQ(server.service.uploaded.size(), 13u);
  EXPECT_EQ(server.service.uploaded[0].header().run_name(), "run-a");
  for (int i = 1; i <= 12; ++i) EXPECT_EQ(server.service.uploaded[i].place().pose().x_m(), i - 1);
  ASSERT_FALSE(progress.empty());
  EXPECT_EQ(progress.back().places_sent, 12u);
  EXPECT_EQ(progress.back().attempt, 2);
  EXPECT_GT(progress.back().bytes_sent, 12u * 32);
}

TEST(ClientFakeServerTest, UploadSourceErrorAbortsWithTheSourceMessage) {
  FakeServer server;
  auto client = MakeClient({server.target()});
  CountingSource source(10);
  source.fail_at = 3;
  v1::TeachRunHeader header;
  header.set_route_id("broken");
  auto response = client->UploadTeachRun(header, source);
  EXPECT_EQ(response.status().code(), absl::StatusCode::kDataLoss);
  EXPECT_NE(response.status().message().find("scan 3"), std::string::npos);
  EXPECT_EQ(source.reads, 4);  // not retried
}

TEST(ClientFakeServerTest, ListRoutesGathersEveryShardAndReportsDeadOnes) {
  FakeServer a, b;
  {
    std::lock_guard<std::mutex> lock(a.service.mutex);
    a.service.routes = {"r1", "r3"};
  }
  {
    std::lock_guard<std::mutex> lock(b.service.mutex);
    b.service.routes = {"r2"};
  }
  const std::string dead = "127.0.0.1:" + std::to_string(PickFreePort());
  auto client = MakeClient({a.target(), b.target(), dead}, "", 2, 2);
  RouteListing listing = client->ListRoutes();
  std::string failures;  // for the failure message: which shards did not answer, and why
  for (const absl::Status& f : listing.failures) failures += f.ToString() + "; ";
  ASSERT_EQ(listing.routes.size(), 3u) << failures;
  EXPECT_EQ(listing.routes[0].route.route_id(), "r1");
  EXPECT_EQ(listing.routes[0].shards, std::vector<std::string>{a.target()});
  EXPECT_EQ(listing.routes[1].shards, std::vector<std::string>{b.target()});
  ASSERT_EQ(listing.failures.size(), 1u);
  EXPECT_NE(listing.failures[0].message().find(dead), std::string::npos);
}

TEST(ClientFakeServerTest, ModelInfoComesFromTheEmbeddingTarget) {
  FakeServer server;
  auto client = MakeClient({server.target()});
  auto info = client->GetModelInfo();
  ASSERT_TRUE(info.ok()) << info.status();
  EXPECT_EQ(info->width(), 32u);
}

}  // namespace
}  // namespace radarplace::client
