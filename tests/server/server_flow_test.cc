// End-to-end flows against an in-process server on loopback with the fake embedder.
#include <gtest/gtest.h>

#include <atomic>
#include <thread>

#include "google/protobuf/util/message_differencer.h"
#include "lib/radar/cartesian.h"
#include "tests/server/test_support.h"

namespace radarplace::server::testing {
namespace {

using google::protobuf::util::MessageDifferencer;

TEST(ServerFlowTest, UploadListLocalizeStreamDelete) {
  auto t = TestServer::Start();
  ASSERT_NE(t, nullptr);
  v1::UploadTeachRunResponse uploaded;
  ASSERT_TRUE(UploadScans(t->map(), {}, &uploaded).ok());
  EXPECT_EQ(uploaded.places_added(), 20u);
  EXPECT_EQ(uploaded.route().num_places(), 20u);
  EXPECT_EQ(uploaded.route().version(), 1u);
  EXPECT_EQ(uploaded.route().model_id(), t->embedder().info().model_id);
  ASSERT_EQ(uploaded.route().runs_size(), 1);
  EXPECT_EQ(uploaded.route().runs(0).first_timestamp_us(), PlaceTime(0));
  EXPECT_EQ(uploaded.route().runs(0).last_timestamp_us(), PlaceTime(19));
  EXPECT_GT(uploaded.route().runs(0).length_m(), 190.0);

  v1::ListRoutesResponse listed;
  ASSERT_TRUE(t->map().ListRoutes(Context().get(), {}, &listed).ok());
  ASSERT_EQ(listed.routes_size(), 1);
  EXPECT_EQ(listed.routes(0).route_id(), "route-a");

  // Unary: a noisy re-observation of place 7 finds place 7 first.
  v1::LocalizeResponse answer;
  ASSERT_TRUE(t->map().LocalizeScan(Context().get(), LocalizeScanRequest("route-a", 7, 20), &answer).ok());
  ASSERT_EQ(answer.candidates_size(), 3);
  const v1::Candidate& best = answer.candidates(0);
  EXPECT_EQ(best.place_index(), 7u);
  EXPECT_EQ(best.rank(), 0u);
  EXPECT_EQ(best.run_name(), "run-1");
  EXPECT_EQ(best.timestamp_us(), PlaceTime(7));
  EXPECT_DOUBLE_EQ(best.pose().x_m(), 70.0);
  EXPECT_DOUBLE_EQ(best.pose().y_m(), -14.0);
  EXPECT_LE(best.kl_divergence(), answer.candidates(1).kl_divergence());
  EXPECT_LT(best.cosine_distance(), answer.candidates(1).cosine_distance());
  EXPECT_TRUE(answer.accepted());  // no thresholds: everything found is accepted
  EXPECT_EQ(answer.query_timestamp_us(), PlaceTime(7) + 500);
  EXPECT_GT(answer.query_uncertainty(), 0.0);

  // Streaming: one response per request, in order.
  auto context = Context();
  auto stream = t->map().LocalizeStream(context.get());
  const std::vector<int> places = {3, 15, 0, 19, 8};
  for (int p : places) ASSERT_TRUE(stream->Write(LocalizeScanRequest("route-a", p, 10)));
  stream->WritesDone();
  v1::LocalizeResponse response;
  size_t received = 0;
  while (stream->Read(&response)) {
    ASSERT_LT(received, places.size());
    EXPECT_EQ(response.sequence(), received);
    EXPECT_EQ(response.candidates(0).place_index(), static_cast<uint64_t>(places[received]));
    ++received;
  }
  EXPECT_TRUE(stream->Finish().ok());
  EXPECT_EQ(received, places.size());

  v1::DeleteRouteRequest del;
  del.set_route_id("route-a");
  v1::DeleteRouteResponse deleted;
  ASSERT_TRUE(t->map().DeleteRoute(Context().get(), del, &deleted).ok());
  EXPECT_TRUE(deleted.deleted());
  v1::GetRouteRequest get;
  get.set_route_id("route-a");
  v1::RouteInfo info;
  EXPECT_EQ(t->map().GetRoute(Context().get(), get, &info).error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(t->map().LocalizeScan(Context().get(), LocalizeScanRequest("route-a", 7), &answer).error_code(),
            grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(t->map().DeleteRoute(Context().get(), del, &deleted).error_code(), grpc::StatusCode::NOT_FOUND);
}

TEST(ServerFlowTest, EmbedMatchesTheModelOnTheSdkConversion) {
  auto t = TestServer::Start();
  ASSERT_NE(t, nullptr);
  v1::ModelInfo info;
  ASSERT_TRUE(t->embedding().GetModelInfo(Context().get(), {}, &info).ok());
  EXPECT_EQ(info.model_id(), t->embedder().info().model_id);
  EXPECT_EQ(info.width(), 64u);
  EXPECT_EQ(info.dim(), 32u);
  radar::CartesianGeometry geometry{64, 2.0};
  EXPECT_EQ(info.bins_needed_oxford(), static_cast<uint32_t>(geometry.BinsNeeded(0.0432)));
  // The request limits a batching client must stay within (the server's defaults).
  EXPECT_EQ(info.max_scans_per_request(), 64u);
  EXPECT_EQ(info.max_message_bytes(), uint64_t{8} << 20);

  v1::EmbedRequest request;
  *request.add_scans() = MakeScan(4, 123);
  *request.add_scans() = MakeScan(5, 456);
  v1::EmbedResponse response;
  ASSERT_TRUE(t->embedding().Embed(Context().get(), request, &response).ok());
  ASSERT_EQ(response.embeddings_size(), 2);
  EXPECT_EQ(response.embeddings(1).timestamp_us(), 456);
  EXPECT_EQ(response.embeddings(0).samples(), 24u);

  // The same image through the converter and the model directly, no server.
  radar::PolarToCartesian converter(geometry, kTestAzimuths, kTestBins, kTestResolution);
  std::vector<float> image(64 * 64);
  v1::PolarScan polar = MakePolarScan(4, 123);
  converter.Convert(reinterpret_cast<const uint8_t*>(polar.power().data()), kTestBins, image.data());
  FakeEmbedder reference;
  auto family = reference.Embed(image.data(), 1, {});
  ASSERT_TRUE(family.ok());
  ASSERT_EQ(response.embeddings(0).mean_size(), 32);
  for (int i = 0; i < 32; ++i) {
    EXPECT_FLOAT_EQ(response.embeddings(0).mean(i), (*family)[0].mean[i]) << i;
    EXPECT_FLOAT_EQ(response.embeddings(0).variance(i), (*family)[0].variance[i]) << i;
  }

  // Cartesian input gives the same family as the polar scan it came from.
  v1::EmbedRequest cartesian;
  v1::CartesianImage* c = cartesian.add_scans()->mutable_cartesian();
  c->set_width(64);
  c->set_metres_per_pixel(2.0);
  c->set_encoding(v1::PIXEL_ENCODING_FLOAT32);
  c->set_pixels(std::string(reinterpret_cast<const char*>(image.data()), image.size() * 4));
  v1::EmbedResponse from_cartesian;
  ASSERT_TRUE(t->embedding().Embed(Context().get(), cartesian, &from_cartesian).ok());
  for (int i = 0; i < 32; ++i) {
    EXPECT_FLOAT_EQ(from_cartesian.embeddings(0).mean(i), response.embeddings(0).mean(i));
  }

  // deterministic_only leaves the family empty.
  request.set_deterministic_only(true);
  ASSERT_TRUE(t->embedding().Embed(Context().get(), request, &response).ok());
  EXPECT_EQ(response.embeddings(0).mean_size(), 0);
  EXPECT_EQ(response.embeddings(0).deterministic_size(), 32);
}

TEST(ServerFlowTest, SecondRunMakesAMultiExperienceRoute) {
  auto t = TestServer::Start();
  ASSERT_NE(t, nullptr);
  ASSERT_TRUE(UploadScans(t->map(), {}).ok());
  UploadSpec second;
  second.run_name = "run-2";
  second.first_place = 100;
  second.num_places = 10;
  v1::UploadTeachRunResponse response;
  ASSERT_TRUE(UploadScans(t->map(), second, &response).ok());
  EXPECT_EQ(response.route().num_places(), 30u);
  EXPECT_EQ(response.route().version(), 2u);
  ASSERT_EQ(response.route().runs_size(), 2);
  EXPECT_EQ(response.route().runs(1).name(), "run-2");

  v1::LocalizeResponse answer;
  ASSERT_TRUE(t->map().LocalizeScan(Context().get(), LocalizeScanRequest("route-a", 104, 10), &answer).ok());
  EXPECT_EQ(answer.candidates(0).run_name(), "run-2");
  EXPECT_EQ(answer.candidates(0).place_index(), 24u);  // places of run-2 follow run-1's 20

  // A run name is unique within its route.
  EXPECT_EQ(UploadScans(t->map(), second).error_code(), grpc::StatusCode::ALREADY_EXISTS);
  // replace=true rebuilds the route from this run alone.
  UploadSpec replace = second;
  replace.run_name = "run-3";
  replace.replace = true;
  ASSERT_TRUE(UploadScans(t->map(), replace, &response).ok());
  EXPECT_EQ(response.route().num_places(), 10u);
  EXPECT_EQ(response.route().runs_size(), 1);
  EXPECT_EQ(response.route().version(), 3u);
}

TEST(ServerFlowTest, CalibratedThresholdsAcceptRepeatsAndRejectStrangers) {
  auto t = TestServer::Start();
  ASSERT_NE(t, nullptr);
  UploadSpec spec;
  spec.num_places = 40;
  spec.calibrate = true;
  v1::UploadTeachRunResponse response;
  ASSERT_TRUE(UploadScans(t->map(), spec, &response).ok());
  const v1::AcceptanceThresholds& th = response.route().thresholds();
  EXPECT_GT(th.max_kl(), 0.0);
  EXPECT_GT(th.max_uncertainty(), 0.0);

  v1::LocalizeResponse answer;
  ASSERT_TRUE(t->map().LocalizeScan(Context().get(), LocalizeScanRequest("route-a", 12, 5), &answer).ok());
  EXPECT_EQ(answer.candidates(0).place_index(), 12u);
  EXPECT_TRUE(answer.accepted()) << answer.reason();
  EXPECT_LT(answer.candidates(0).kl_divergence(), th.max_kl());
  EXPECT_DOUBLE_EQ(answer.thresholds().max_kl(), th.max_kl());
  EXPECT_DOUBLE_EQ(answer.thresholds().max_uncertainty(), th.max_uncertainty());

  int rejected = 0;
  for (int stranger = 500; stranger < 520; ++stranger) {
    ASSERT_TRUE(t->map().LocalizeScan(Context().get(), LocalizeScanRequest("route-a", stranger), &answer).ok());
    if (!answer.accepted()) {
      ++rejected;
      EXPECT_NE(answer.reason().find("max_kl"), std::string::npos) << answer.reason();
    }
  }
  EXPECT_GE(rejected, 15);  // the 5 % quantile rule should reject nearly all unseen places

  // Too short a run cannot be calibrated (no place outside another's 2.5 s window).
  UploadSpec short_run;
  short_run.route_id = "short";
  short_run.num_places = 3;
  short_run.calibrate = true;
  EXPECT_EQ(UploadScans(t->map(), short_run).error_code(), grpc::StatusCode::FAILED_PRECONDITION);
}

TEST(ServerFlowTest, ExplicitThresholdsAndUncertaintyRule) {
  TestServerOptions options;
  auto t = TestServer::Start(options);
  ASSERT_NE(t, nullptr);
  UploadSpec spec;
  spec.thresholds.set_max_kl(1e9);
  spec.thresholds.set_max_uncertainty(1e-9);  // below the fake model's variance
  ASSERT_TRUE(UploadScans(t->map(), spec).ok());
  v1::LocalizeResponse answer;
  ASSERT_TRUE(t->map().LocalizeScan(Context().get(), LocalizeScanRequest("route-a", 3), &answer).ok());
  EXPECT_FALSE(answer.accepted());
  EXPECT_NE(answer.reason().find("max_uncertainty"), std::string::npos) << answer.reason();
}

TEST(ServerFlowTest, RestartKeepsRoutesAndAnswersIdentically) {
  std::string data_dir = MakeTempDir("restart");
  v1::LocalizeResponse before;
  v1::ListRoutesResponse listed_before;
  {
    TestServerOptions options;
    options.data_dir = data_dir;
    auto t = TestServer::Start(options);
    ASSERT_NE(t, nullptr);
    UploadSpec spec;
    spec.num_places = 30;
    spec.calibrate = true;
    ASSERT_TRUE(UploadScans(t->map(), spec).ok());
    UploadSpec second;
    second.route_id = "route-b";
    second.first_place = 200;
    ASSERT_TRUE(UploadScans(t->map(), second).ok());
    ASSERT_TRUE(t->map().LocalizeScan(Context().get(), LocalizeScanRequest("route-a", 11, 30, 10), &before).ok());
    ASSERT_TRUE(t->map().ListRoutes(Context().get(), {}, &listed_before).ok());
  }
  TestServerOptions options;
  options.data_dir = data_dir;
  auto t = TestServer::Start(options);
  ASSERT_NE(t, nullptr);
  v1::ListRoutesResponse listed_after;
  ASSERT_TRUE(t->map().ListRoutes(Context().get(), {}, &listed_after).ok());
  EXPECT_TRUE(MessageDifferencer::Equals(listed_before, listed_after))
      << listed_before.DebugString() << "\nvs\n" << listed_after.DebugString();
  v1::LocalizeResponse after;
  ASSERT_TRUE(t->map().LocalizeScan(Context().get(), LocalizeScanRequest("route-a", 11, 30, 10), &after).ok());
  EXPECT_TRUE(MessageDifferencer::Equals(before, after)) << before.DebugString() << "\nvs\n"
                                                         << after.DebugString();
}

TEST(ServerFlowTest, BrokenUploadLeavesThePreviousVersion) {
  std::string data_dir = MakeTempDir("broken");
  TestServerOptions options;
  options.data_dir = data_dir;
  auto t = TestServer::Start(options);
  ASSERT_NE(t, nullptr);
  ASSERT_TRUE(UploadScans(t->map(), {}).ok());

  {  // A replacing upload whose client goes away mid-stream.
    grpc::ClientContext context;
    v1::UploadTeachRunResponse response;
    auto writer = t->map().UploadTeachRun(&context, &response);
    v1::UploadTeachRunRequest header;
    header.mutable_header()->set_route_id("route-a");
    header.mutable_header()->set_run_name("run-2");
    header.mutable_header()->set_replace(true);
    ASSERT_TRUE(writer->Write(header));
    for (int i = 0; i < 5; ++i) {
      v1::UploadTeachRunRequest message;
      *message.mutable_place()->mutable_scan() = MakeScan(300 + i, PlaceTime(i));
      ASSERT_TRUE(writer->Write(message));
    }
    context.TryCancel();
    EXPECT_EQ(writer->Finish().error_code(), grpc::StatusCode::CANCELLED);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(200));  // the server sees the break
  v1::GetRouteRequest get;
  get.set_route_id("route-a");
  v1::RouteInfo info;
  ASSERT_TRUE(t->map().GetRoute(Context().get(), get, &info).ok());
  EXPECT_EQ(info.version(), 1u);
  EXPECT_EQ(info.num_places(), 20u);
  ASSERT_EQ(info.runs_size(), 1);
  EXPECT_EQ(info.runs(0).name(), "run-1");

  // A stream rejected mid-way (a bad place) also commits nothing.
  {
    auto context = Context();
    v1::UploadTeachRunResponse response;
    auto writer = t->map().UploadTeachRun(context.get(), &response);
    v1::UploadTeachRunRequest header;
    header.mutable_header()->set_route_id("route-a");
    header.mutable_header()->set_run_name("run-3");
    writer->Write(header);
    v1::UploadTeachRunRequest good;
    *good.mutable_place()->mutable_scan() = MakeScan(400, PlaceTime(400));
    writer->Write(good);
    v1::UploadTeachRunRequest bad;
    bad.mutable_place()->mutable_embedding()->set_model_id(t->embedder().info().model_id);
    bad.mutable_place()->mutable_embedding()->add_mean(1.0f);
    writer->Write(bad);
    writer->WritesDone();
    EXPECT_EQ(writer->Finish().error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  }
  t->Stop();
  auto restarted = TestServer::Start(options);
  ASSERT_NE(restarted, nullptr);
  ASSERT_TRUE(restarted->map().GetRoute(Context().get(), get, &info).ok());
  EXPECT_EQ(info.version(), 1u);
  EXPECT_EQ(info.num_places(), 20u);
}

TEST(ServerFlowTest, LocalizingWhileATeachRunUploads) {
  auto t = TestServer::Start();
  ASSERT_NE(t, nullptr);
  ASSERT_TRUE(UploadScans(t->map(), {}).ok());
  std::atomic<bool> done{false};
  std::atomic<int> failures{0};
  std::atomic<int> answered{0};
  std::atomic<uint64_t> max_seen{0};
  std::vector<std::thread> readers;
  for (int r = 0; r < 3; ++r) {
    readers.emplace_back([&, r] {
      uint64_t last = 0;
      while (!done.load()) {
        v1::LocalizeResponse answer;
        grpc::Status s = t->map().LocalizeScan(Context().get(), LocalizeScanRequest("route-a", 5 + r), &answer);
        if (!s.ok() || answer.candidates(0).place_index() != static_cast<uint64_t>(5 + r)) {
          ++failures;
          continue;
        }
        v1::GetRouteRequest get;
        get.set_route_id("route-a");
        v1::RouteInfo info;
        if (!t->map().GetRoute(Context().get(), get, &info).ok() || info.num_places() < last) ++failures;
        last = info.num_places();
        if (last > max_seen) max_seen = last;
        // A snapshot is all-or-nothing: 20 places before, 20 + 30 after.
        if (last != 20 && last != 50) ++failures;
        ++answered;
      }
    });
  }
  UploadSpec second;
  second.run_name = "run-2";
  second.first_place = 1000;
  second.num_places = 30;
  ASSERT_TRUE(UploadScans(t->map(), second).ok());
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  done = true;
  for (auto& reader : readers) reader.join();
  EXPECT_EQ(failures.load(), 0);
  EXPECT_GT(answered.load(), 3);
  EXPECT_EQ(max_seen.load(), 50u);
}

// An embedding-only server and a map-only server that embeds through it.
void StartSplitServers(std::unique_ptr<TestServer>* embedder, std::unique_ptr<TestServer>* mapper) {
  TestServerOptions embed_only;
  embed_only.map_service = false;
  *embedder = TestServer::Start(embed_only);
  ASSERT_NE(*embedder, nullptr);
  TestServerOptions map_only;
  map_only.embedding_service = false;
  map_only.embedding_target = (*embedder)->target();
  *mapper = TestServer::Start(map_only);
  ASSERT_NE(*mapper, nullptr);
}

TEST(ServerFlowTest, MapServerEmbedsThroughARemoteEmbeddingService) {
  std::unique_ptr<TestServer> embedder, mapper;
  ASSERT_NO_FATAL_FAILURE(StartSplitServers(&embedder, &mapper));
  ASSERT_TRUE(UploadScans(mapper->map(), {}).ok());
  EXPECT_GT(embedder->embedder().images(), 0);  // the embedding server did the work
  v1::LocalizeResponse answer;
  ASSERT_TRUE(mapper->map().LocalizeScan(Context().get(), LocalizeScanRequest("route-a", 9, 10), &answer).ok());
  EXPECT_EQ(answer.candidates(0).place_index(), 9u);
  // The map server does not serve the embedding service itself.
  v1::ModelInfo info;
  EXPECT_EQ(mapper->embedding().GetModelInfo(Context().get(), {}, &info).error_code(),
            grpc::StatusCode::UNIMPLEMENTED);
}

// Oxford-sized scans (400 azimuths cropped to the 2,100 bins the model reads, ~840 kB
// each) through a remote embedding service: the upload's embedding groups must stay
// under the 8 MiB message limit (16 such scans would not).
TEST(ServerFlowTest, RemoteEmbeddingGroupsStayUnderTheMessageLimit) {
  std::unique_ptr<TestServer> embedder, mapper;
  ASSERT_NO_FATAL_FAILURE(StartSplitServers(&embedder, &mapper));
  auto context = Context();
  v1::UploadTeachRunResponse response;
  auto writer = mapper->map().UploadTeachRun(context.get(), &response);
  v1::UploadTeachRunRequest header;
  header.mutable_header()->set_route_id("oxford-sized");
  header.mutable_header()->set_run_name("r");
  writer->Write(header);
  constexpr int kAzimuths = 400, kBins = 2100, kPlaces = 20;
  for (int i = 0; i < kPlaces; ++i) {
    v1::UploadTeachRunRequest m;
    m.mutable_place()->mutable_pose()->set_x_m(5.0 * i);
    v1::PolarScan* polar = m.mutable_place()->mutable_scan()->mutable_polar();
    polar->set_timestamp_us(PlaceTime(i));
    polar->set_num_azimuths(kAzimuths);
    polar->set_num_bins(kBins);
    polar->set_range_resolution_m(0.0432);
    std::string power(static_cast<size_t>(kAzimuths) * kBins, '\0');
    for (size_t k = 0; k < power.size(); k += 997) power[k] = static_cast<char>(100 + (k + i) % 150);
    polar->set_power(power);
    ASSERT_TRUE(writer->Write(m));
  }
  writer->WritesDone();
  grpc::Status status = writer->Finish();
  ASSERT_TRUE(status.ok()) << status.error_message();
  EXPECT_EQ(response.route().num_places(), static_cast<uint64_t>(kPlaces));
  EXPECT_EQ(embedder->embedder().images(), kPlaces);
}

}  // namespace
}  // namespace radarplace::server::testing
