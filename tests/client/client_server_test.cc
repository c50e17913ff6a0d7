// The client library against the real in-process server (FakeEmbedder model):
// streamed teach uploads, streaming localization, client-side preparation, roles and
// tokens, unknown routes, a server that comes up late, a server that goes away.
#include <gtest/gtest.h>

#include <future>
#include <thread>

#include "client/foray_places.h"
#include "client/recall_summary.h"
#include "client/scan_preparation.h"
#include "lib/radar/foray.h"
#include "tests/client/fake_map_service.h"
#include "tests/client/server_fixture.h"

namespace radarplace::client {
namespace {

using namespace testing;  // NOLINT: the fixture helpers

absl::StatusOr<v1::UploadTeachRunResponse> Teach(const RadarplaceClient& client,
                                                 const std::string& route,
                                                 Preparation preparation, size_t every = 1) {
  auto info = client.GetModelInfo();
  if (!info.ok()) return info.status();
  ScanPreparer preparer(preparation, *info);
  auto source = ForayPlaceSource::Open(World().teach, preparer, every);
  if (!source.ok()) return source.status();
  v1::TeachRunHeader header;
  header.set_route_id(route);
  header.set_run_name("teach-1");
  return client.UploadTeachRun(header, **source);
}

TEST(ClientServerTest, UploadsThenLocalizesAStreamInOrder) {
  // The recall bar below is the fake embedder's own on this street; Scan Context over
  // the fake model's 22 m reaches 0.77 here, and its effect is measured on real worlds.
  ServerSpec spec;
  spec.scan_context_rerank = 0;
  auto server = StartTestServer(spec);
  auto client = ClientFor({server->target()}, kOperatorToken);
  size_t last_sent = 0;
  auto info = client->GetModelInfo();
  ASSERT_TRUE(info.ok()) << info.status();
  ScanPreparer preparer(Preparation::kCropped, *info);
  auto source = ForayPlaceSource::Open(World().teach, preparer);
  ASSERT_TRUE(source.ok()) << source.status();
  v1::TeachRunHeader header;
  header.set_route_id("street");
  header.set_run_name("teach-1");
  auto uploaded = client->UploadTeachRun(header, **source,
                                         [&](const UploadProgress& p) { last_sent = p.places_sent; });
  ASSERT_TRUE(uploaded.ok()) << uploaded.status();
  EXPECT_EQ(uploaded->places_added(), 40u);
  EXPECT_EQ(last_sent, 40u);
  auto route = client->GetRoute("street");
  ASSERT_TRUE(route.ok()) << route.status();
  EXPECT_EQ(route->num_places(), 40u);
  EXPECT_EQ(route->runs_size(), 1);

  auto query = radar::Foray::Open(World().query);
  ASSERT_TRUE(query.ok());
  auto session = client->OpenLocalizeSession("street", /*window=*/4);
  std::vector<QueryOutcome> outcomes;
  std::thread receiver([&] {
    for (size_t k = 0; k < query->size(); ++k) {
      auto result = session->Receive();
      ASSERT_TRUE(result.ok()) << result.status();
      EXPECT_EQ(result->sequence, k);
      EXPECT_EQ(result->response.query_timestamp_us(), query->timestamps_us()[k]);
      ASSERT_GT(result->response.candidates_size(), 0);
      const auto& best = result->response.candidates(0).pose();
      outcomes.push_back({query->poses()[k], radar::Pose2D{best.x_m(), best.y_m(), best.yaw_rad()},
                          result->response.accepted()});
    }
  });
  for (size_t k = 0; k < query->size(); ++k) {
    auto scan = query->ReadScan(k);
    ASSERT_TRUE(scan.ok());
    auto wire = preparer.Prepare(*scan);
    ASSERT_TRUE(wire.ok());
    ASSERT_TRUE(session->Send(*wire).ok());
  }
  EXPECT_TRUE(session->Finish().ok());
  receiver.join();
  auto map = radar::Foray::Open(World().teach);
  const RecallSummary recall = SummarizeRecall(outcomes, map->poses());
  EXPECT_EQ(recall.all.eligible, 30u);
  EXPECT_GE(recall.all.recall(), 0.8) << FormatRecall(recall);
  EXPECT_EQ(recall.rev.eligible, 0u);
}

// All three preparations find the same places, with Scan Context re-ranking off and on
// (the default): cropped scans describe as whole ones, and Cartesian images carry the
// descriptor the client made from the polar scan before converting it.
void CheckPreparations(bool rerank) {
  ServerSpec spec;
  if (!rerank) spec.scan_context_rerank = 0;
  auto server = StartTestServer(spec);
  auto client = ClientFor({server->target()}, kOperatorToken);
  ASSERT_TRUE(Teach(*client, "street", Preparation::kPolar, 2).ok());
  auto info = client->GetModelInfo();
  ASSERT_TRUE(info.ok());
  auto query = radar::Foray::Open(World().query);
  ASSERT_TRUE(query.ok());
  size_t bytes[3] = {0, 0, 0};
  const Preparation kinds[3] = {Preparation::kPolar, Preparation::kCropped, Preparation::kCartesian};
  for (size_t k = 0; k < query->size(); k += 6) {
    auto scan = query->ReadScan(k);
    ASSERT_TRUE(scan.ok());
    uint64_t best[3];
    bool compared[3];
    for (int m = 0; m < 3; ++m) {
      ScanPreparer preparer(kinds[m], *info);
      v1::LocalizeRequest request;
      request.set_route_id("street");
      *request.mutable_scan() = *preparer.Prepare(*scan);
      size_t sent = 0;
      auto response = client->LocalizeScan(request, &sent);
      ASSERT_TRUE(response.ok()) << response.status();
      ASSERT_GT(response->candidates_size(), 0);
      best[m] = response->candidates(0).place_index();
      compared[m] = response->candidates(0).scan_context_compared();
      bytes[m] = sent;
    }
    EXPECT_EQ(best[0], best[1]) << "scan " << k;  // cropping drops only unread bins
    EXPECT_EQ(compared[0], rerank) << "scan " << k;
    EXPECT_EQ(compared[1], rerank) << "scan " << k;
    EXPECT_EQ(compared[2], rerank) << "scan " << k;
    EXPECT_EQ(best[0], best[2]) << "scan " << k;  // 8-bit images: same match
  }
  EXPECT_LT(bytes[1], bytes[0]);
  EXPECT_LT(bytes[2] * 10, bytes[1]);
}

TEST(ClientServerTest, PreparedScansMatchLikeWholeScansWithFewerBytes) {
  CheckPreparations(/*rerank=*/false);
  CheckPreparations(/*rerank=*/true);
}

// The descriptor a Cartesian image carries is the one the embedding service makes from
// the same scan sent polar, cropped or whole; with rows flagged invalid too, which every
// path reads as recorded (the flags change neither the family nor the descriptor).
TEST(ClientServerTest, CartesianImagesCarryThePolarScansDescriptor) {
  auto server = StartTestServer();
  auto client = ClientFor({server->target()}, kOperatorToken);
  auto info = client->GetModelInfo();
  ASSERT_TRUE(info.ok());
  auto query = radar::Foray::Open(World().query);
  ASSERT_TRUE(query.ok());
  auto scan = query->ReadScan(3);
  ASSERT_TRUE(scan.ok());
  radar::PolarScan flagged = *scan;
  for (int a = 0; a < flagged.num_azimuths(); a += 7) flagged.valid[a] = 0;
  auto unflagged = client->Embed({*ScanPreparer(Preparation::kPolar, *info).Prepare(*scan)});
  ASSERT_TRUE(unflagged.ok() && !unflagged->empty()) << unflagged.status();
  for (const radar::PolarScan* s : {&*scan, &flagged}) {
    for (Preparation polar : {Preparation::kPolar, Preparation::kCropped}) {
      auto embedded = client->Embed({*ScanPreparer(polar, *info).Prepare(*s)});
      ASSERT_TRUE(embedded.ok()) << embedded.status();
      ASSERT_FALSE(embedded->empty());
      ASSERT_TRUE(embedded->front().has_scan_context());
      const auto image = ScanPreparer(Preparation::kCartesian, *info).Prepare(*s);
      ASSERT_TRUE(image.ok() && image->cartesian().has_scan_context());
      EXPECT_EQ(image->cartesian().scan_context().SerializeAsString(),
                embedded->front().scan_context().SerializeAsString())
          << PreparationName(polar);
      // Without the descriptor: the same image, 4.8 kB lighter.
      const auto bare = ScanPreparer(Preparation::kCartesian, *info, false).Prepare(*s);
      ASSERT_TRUE(bare.ok());
      EXPECT_FALSE(bare->cartesian().has_scan_context());
      EXPECT_EQ(bare->cartesian().pixels(), image->cartesian().pixels());
      EXPECT_GE(image->ByteSizeLong() - bare->ByteSizeLong(), 40u * 120u);
      EXPECT_LE(image->ByteSizeLong() - bare->ByteSizeLong(), 40u * 120u + 32u);
      if (polar == Preparation::kPolar) {
        ASSERT_EQ(embedded->front().mean_size(), unflagged->front().mean_size());
        for (int k = 0; k < embedded->front().mean_size(); ++k) {
          ASSERT_EQ(embedded->front().mean(k), unflagged->front().mean(k)) << k;
        }
      }
    }
  }
}

TEST(ClientServerTest, EmbedSplitsScansIntoRequestsAndKeepsTheirOrder) {
  auto server = StartTestServer();
  auto client = ClientFor({server->target()}, kVehicleToken);
  auto info = client->GetModelInfo();
  ASSERT_TRUE(info.ok()) << info.status();
  ScanPreparer preparer(Preparation::kCartesian, *info);
  auto query = radar::Foray::Open(World().query);
  ASSERT_TRUE(query.ok());
  std::vector<v1::Scan> scans;
  for (size_t k = 0; k < 11; ++k) {
    auto scan = query->ReadScan(k);
    ASSERT_TRUE(scan.ok());
    scans.push_back(*preparer.Prepare(*scan));
  }
  // 11 scans in requests of 4: three requests, answered in the scans' order, each
  // family the one that scan gets alone (families are a function of their scan).
  auto batched = client->Embed(scans, /*samples=*/0, /*per_request=*/4);
  ASSERT_TRUE(batched.ok()) << batched.status();
  ASSERT_EQ(batched->size(), scans.size());
  for (size_t k = 0; k < scans.size(); ++k) {
    auto alone = client->Embed({scans[k]});  // the limits are read once, then reused
    ASSERT_TRUE(alone.ok()) << alone.status();
    ASSERT_EQ(alone->size(), 1u);
    EXPECT_EQ((*batched)[k].timestamp_us(), query->timestamps_us()[k]);
    EXPECT_EQ((*batched)[k].model_id(), info->model_id());
    ASSERT_EQ((*batched)[k].mean_size(), (*alone)[0].mean_size());
    for (int i = 0; i < (*alone)[0].mean_size(); ++i) {
      ASSERT_EQ((*batched)[k].mean(i), (*alone)[0].mean(i)) << "scan " << k << " dim " << i;
    }
  }
  EXPECT_TRUE(client->Embed({}).ok());  // nothing to send is not an error
}

TEST(ClientServerTest, TokensAndRolesAreEnforced) {
  auto server = StartTestServer();
  auto anonymous = ClientFor({server->target()}, "");
  EXPECT_EQ(anonymous->GetRoute("street").status().code(), absl::StatusCode::kUnauthenticated);
  auto wrong = ClientFor({server->target()}, "not-a-token");
  EXPECT_EQ(wrong->ListRoutes().failures.at(0).code(), absl::StatusCode::kUnauthenticated);
  auto vehicle = ClientFor({server->target()}, kVehicleToken);
  EXPECT_EQ(Teach(*vehicle, "street", Preparation::kCropped, 4).status().code(),
            absl::StatusCode::kPermissionDenied);
  auto op = ClientFor({server->target()}, kOperatorToken);
  ASSERT_TRUE(Teach(*op, "street", Preparation::kCropped, 4).ok());
  EXPECT_TRUE(vehicle->GetRoute("street").ok());
  EXPECT_EQ(vehicle->DeleteRoute("street").status().code(), absl::StatusCode::kPermissionDenied);
  auto deleted = op->DeleteRoute("street");
  ASSERT_TRUE(deleted.ok());
  EXPECT_TRUE(*deleted);
}

TEST(ClientServerTest, UnknownRouteIsNotFound) {
  auto server = StartTestServer();
  auto client = ClientFor({server->target()}, kVehicleToken);
  auto status = client->GetRoute("no-such-route").status();
  EXPECT_EQ(status.code(), absl::StatusCode::kNotFound);
  auto info = client->GetModelInfo();
  ASSERT_TRUE(info.ok());
  auto query = radar::Foray::Open(World().query);
  ScanPreparer preparer(Preparation::kCartesian, *info);
  v1::LocalizeRequest request;
  request.set_route_id("no-such-route");
  *request.mutable_scan() = *preparer.Prepare(*query->ReadScan(0));
  EXPECT_EQ(client->LocalizeScan(request).status().code(), absl::StatusCode::kNotFound);
}

TEST(ClientServerTest, RetriesReachAServerThatStartsLate) {
  const int port = PickFreePort();
  auto client = ClientFor({"127.0.0.1:" + std::to_string(port)}, kVehicleToken, /*attempts=*/10);
  auto listing = std::async(std::launch::async, [&] { return client->ListRoutes(); });
  std::this_thread::sleep_for(std::chrono::milliseconds(400));
  ServerSpec spec;
  spec.port = port;
  auto server = StartTestServer(spec);
  RouteListing result = listing.get();
  EXPECT_TRUE(result.failures.empty()) << result.failures[0];
}

TEST(ClientServerTest, StoppedServerIsUnavailable) {
  auto server = StartTestServer();
  auto client = ClientFor({server->target()}, kVehicleToken, /*attempts=*/2);
  ASSERT_TRUE(client->ListRoutes().failures.empty());
  server->Shutdown(absl::Milliseconds(100));
  EXPECT_EQ(client->GetRoute("street").status().code(), absl::StatusCode::kUnavailable);
}

}  // namespace
}  // namespace radarplace::client
