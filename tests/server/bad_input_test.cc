// Every kind of bad input gets the right code and a message naming the field.
#include <gtest/gtest.h>

#include <cmath>

#include "tests/server/test_support.h"

namespace radarplace::server::testing {
namespace {

class BadInputTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    server_ = TestServer::Start().release();
    ASSERT_NE(server_, nullptr);
    ASSERT_TRUE(UploadScans(server_->map(), {}).ok());
  }
  static void TearDownTestSuite() {
    delete server_;
    server_ = nullptr;
  }

  // Expects `status` to carry `code` and mention every fragment.
  static void ExpectError(const grpc::Status& status, grpc::StatusCode code,
                          std::initializer_list<const char*> fragments) {
    EXPECT_EQ(status.error_code(), code) << status.error_message();
    for (const char* fragment : fragments) {
      EXPECT_NE(status.error_message().find(fragment), std::string::npos)
          << "\"" << status.error_message() << "\" lacks \"" << fragment << "\"";
    }
  }

  static grpc::Status EmbedOne(const v1::Scan& scan) {
    v1::EmbedRequest request;
    *request.add_scans() = scan;
    v1::EmbedResponse response;
    return server_->embedding().Embed(Context().get(), request, &response);
  }

  static grpc::Status LocalizeEmbedding(const v1::Embedding& embedding, const std::string& route = "route-a") {
    v1::LocalizeRequest request;
    request.set_route_id(route);
    *request.mutable_embedding() = embedding;
    v1::LocalizeResponse response;
    return server_->map().LocalizeScan(Context().get(), request, &response);
  }

  static v1::Embedding GoodEmbedding() {
    v1::EmbedRequest request;
    *request.add_scans() = MakeScan(3, 1);
    v1::EmbedResponse response;
    EXPECT_TRUE(server_->embedding().Embed(Context().get(), request, &response).ok());
    return response.embeddings(0);
  }

  static TestServer* server_;
};

TestServer* BadInputTest::server_ = nullptr;

TEST_F(BadInputTest, EmbedRequestShape) {
  v1::EmbedRequest empty;
  v1::EmbedResponse response;
  ExpectError(server_->embedding().Embed(Context().get(), empty, &response),
              grpc::StatusCode::INVALID_ARGUMENT, {"scans", "empty"});
  v1::EmbedRequest many;
  for (int i = 0; i < 65; ++i) *many.add_scans() = MakeScan(i, i);
  ExpectError(server_->embedding().Embed(Context().get(), many, &response),
              grpc::StatusCode::INVALID_ARGUMENT, {"scans", "64"});
  v1::EmbedRequest samples;
  *samples.add_scans() = MakeScan(1, 1);
  samples.set_samples(1000);
  ExpectError(server_->embedding().Embed(Context().get(), samples, &response),
              grpc::StatusCode::INVALID_ARGUMENT, {"samples", "1000"});
  ExpectError(EmbedOne(v1::Scan()), grpc::StatusCode::INVALID_ARGUMENT, {"scans[0]", "empty scan"});
}

TEST_F(BadInputTest, PolarScanFields) {
  auto with = [](auto mutate) {
    v1::Scan scan = MakeScan(1, 1);
    mutate(scan.mutable_polar());
    return scan;
  };
  ExpectError(EmbedOne(with([](v1::PolarScan* p) { p->set_power(p->power().substr(10)); })),
              grpc::StatusCode::INVALID_ARGUMENT, {"scans[0].polar.power", "12800", "12790"});
  ExpectError(EmbedOne(with([](v1::PolarScan* p) { p->clear_power(); })),
              grpc::StatusCode::INVALID_ARGUMENT, {"scans[0].polar.power", "empty"});
  ExpectError(EmbedOne(with([](v1::PolarScan* p) { p->set_num_azimuths(1); })),
              grpc::StatusCode::INVALID_ARGUMENT, {"num_azimuths", "got 1"});
  ExpectError(EmbedOne(with([](v1::PolarScan* p) { p->set_num_bins(9000); })),
              grpc::StatusCode::INVALID_ARGUMENT, {"num_bins", "9000"});
  ExpectError(EmbedOne(with([](v1::PolarScan* p) { p->set_range_resolution_m(0); })),
              grpc::StatusCode::INVALID_ARGUMENT, {"range_resolution_m"});
  ExpectError(EmbedOne(with([](v1::PolarScan* p) { p->set_range_resolution_m(std::nan("")); })),
              grpc::StatusCode::INVALID_ARGUMENT, {"range_resolution_m"});
  ExpectError(EmbedOne(with([](v1::PolarScan* p) { p->add_azimuths_rad(0.0); })),
              grpc::StatusCode::INVALID_ARGUMENT, {"azimuths_rad", "expected 64"});
  ExpectError(EmbedOne(with([](v1::PolarScan* p) {
                for (int a = 0; a < kTestAzimuths; ++a) p->add_azimuths_rad(a == 5 ? 0.0 : 0.098 * a);
              })),
              grpc::StatusCode::INVALID_ARGUMENT, {"azimuths_rad[5]", "not increasing"});
  ExpectError(EmbedOne(with([](v1::PolarScan* p) { p->add_azimuth_timestamps_us(1); })),
              grpc::StatusCode::INVALID_ARGUMENT, {"azimuth_timestamps_us"});
  ExpectError(EmbedOne(with([](v1::PolarScan* p) { p->set_valid("abc"); })),
              grpc::StatusCode::INVALID_ARGUMENT, {"valid", "64"});
}

TEST_F(BadInputTest, CartesianImageFields) {
  auto image = [](uint32_t width, double mpp, v1::PixelEncoding encoding, std::string pixels) {
    v1::Scan scan;
    v1::CartesianImage* c = scan.mutable_cartesian();
    c->set_width(width);
    c->set_metres_per_pixel(mpp);
    c->set_encoding(encoding);
    c->set_pixels(std::move(pixels));
    return scan;
  };
  const std::string ok8(64 * 64, '\x10');
  EXPECT_TRUE(EmbedOne(image(64, 2.0, v1::PIXEL_ENCODING_UINT8, ok8)).ok());
  ExpectError(EmbedOne(image(128, 2.0, v1::PIXEL_ENCODING_UINT8, ok8)),
              grpc::StatusCode::INVALID_ARGUMENT, {"scans[0].cartesian.width", "64", "128"});
  ExpectError(EmbedOne(image(64, 0.5, v1::PIXEL_ENCODING_UINT8, ok8)),
              grpc::StatusCode::INVALID_ARGUMENT, {"metres_per_pixel"});
  ExpectError(EmbedOne(image(64, 2.0, v1::PIXEL_ENCODING_UINT8, "")),
              grpc::StatusCode::INVALID_ARGUMENT, {"pixels", "4096"});
  std::vector<float> floats(64 * 64, 0.5f);
  floats[77] = std::nanf("");
  ExpectError(EmbedOne(image(64, 2.0, v1::PIXEL_ENCODING_FLOAT32,
                             std::string(reinterpret_cast<const char*>(floats.data()), floats.size() * 4))),
              grpc::StatusCode::INVALID_ARGUMENT, {"pixels[77]"});
}

TEST_F(BadInputTest, OversizedMessageIsRefusedByTheTransport) {
  v1::Scan scan = MakeScan(1, 1);
  scan.mutable_polar()->set_power(std::string(9 << 20, '\0'));  // over the 8 MiB limit
  EXPECT_EQ(EmbedOne(scan).error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  // A real Oxford scan (400 × 3768 bytes, 1.5 MB) fits.
  v1::Scan oxford;
  v1::PolarScan* p = oxford.mutable_polar();
  p->set_num_azimuths(400);
  p->set_num_bins(3768);
  p->set_range_resolution_m(0.0432);
  p->set_power(std::string(400 * 3768, '\x20'));
  EXPECT_TRUE(EmbedOne(oxford).ok());
}

TEST_F(BadInputTest, LocalizeFields) {
  v1::LocalizeResponse response;
  ExpectError(server_->map().LocalizeScan(Context().get(), LocalizeScanRequest("nowhere", 1), &response),
              grpc::StatusCode::NOT_FOUND, {"route_id", "nowhere"});
  ExpectError(server_->map().LocalizeScan(Context().get(), LocalizeScanRequest("", 1), &response),
              grpc::StatusCode::INVALID_ARGUMENT, {"route_id"});
  v1::LocalizeRequest no_query;
  no_query.set_route_id("route-a");
  ExpectError(server_->map().LocalizeScan(Context().get(), no_query, &response),
              grpc::StatusCode::INVALID_ARGUMENT, {"query"});
  v1::LocalizeRequest big_k = LocalizeScanRequest("route-a", 1);
  big_k.set_top_k(101);
  ExpectError(server_->map().LocalizeScan(Context().get(), big_k, &response),
              grpc::StatusCode::INVALID_ARGUMENT, {"top_k", "101"});
  v1::LocalizeRequest bad_scan = LocalizeScanRequest("route-a", 1);
  bad_scan.mutable_scan()->mutable_polar()->set_num_bins(3);
  ExpectError(server_->map().LocalizeScan(Context().get(), bad_scan, &response),
              grpc::StatusCode::INVALID_ARGUMENT, {"scan", "power"});

  const v1::Embedding good = GoodEmbedding();
  EXPECT_TRUE(LocalizeEmbedding(good).ok());
  v1::Embedding e = good;
  e.mutable_mean()->RemoveLast();
  ExpectError(LocalizeEmbedding(e), grpc::StatusCode::INVALID_ARGUMENT, {"embedding.mean", "32", "31"});
  e = good;
  e.clear_variance();
  ExpectError(LocalizeEmbedding(e), grpc::StatusCode::INVALID_ARGUMENT, {"embedding.variance"});
  e = good;
  e.set_mean(4, std::nanf(""));
  ExpectError(LocalizeEmbedding(e), grpc::StatusCode::INVALID_ARGUMENT, {"embedding.mean[4]", "finite"});
  e = good;
  e.set_variance(2, -1.0f);
  ExpectError(LocalizeEmbedding(e), grpc::StatusCode::INVALID_ARGUMENT, {"embedding.variance[2]"});
  e = good;
  for (int i = 0; i < e.mean_size(); ++i) e.set_mean(i, 0.0f);
  ExpectError(LocalizeEmbedding(e), grpc::StatusCode::INVALID_ARGUMENT, {"embedding.mean", "zero"});
  e = good;
  e.set_model_id("another-model");
  ExpectError(LocalizeEmbedding(e), grpc::StatusCode::FAILED_PRECONDITION,
              {"embedding.model_id", "another-model"});
  e.clear_model_id();
  ExpectError(LocalizeEmbedding(e), grpc::StatusCode::INVALID_ARGUMENT, {"embedding.model_id"});
}

TEST_F(BadInputTest, LocalizeStreamNamesTheBadMessage) {
  auto context = Context();
  auto stream = server_->map().LocalizeStream(context.get());
  ASSERT_TRUE(stream->Write(LocalizeScanRequest("route-a", 1)));
  ASSERT_TRUE(stream->Write(LocalizeScanRequest("route-a", 2)));
  stream->Write(LocalizeScanRequest("nowhere", 3));
  stream->WritesDone();
  v1::LocalizeResponse response;
  int answered = 0;
  while (stream->Read(&response)) ++answered;
  EXPECT_EQ(answered, 2);
  ExpectError(stream->Finish(), grpc::StatusCode::NOT_FOUND, {"nowhere"});
}

TEST_F(BadInputTest, UploadStreamShape) {
  auto upload = [](const std::vector<v1::UploadTeachRunRequest>& messages) {
    auto context = Context();
    v1::UploadTeachRunResponse response;
    auto writer = server_->map().UploadTeachRun(context.get(), &response);
    for (const auto& m : messages) writer->Write(m);
    writer->WritesDone();
    return writer->Finish();
  };
  auto header = [](const std::string& route, const std::string& run) {
    v1::UploadTeachRunRequest m;
    m.mutable_header()->set_route_id(route);
    m.mutable_header()->set_run_name(run);
    return m;
  };
  auto place = [](int i) {
    v1::UploadTeachRunRequest m;
    *m.mutable_place()->mutable_scan() = MakeScan(i, PlaceTime(i));
    return m;
  };
  ExpectError(upload({}), grpc::StatusCode::INVALID_ARGUMENT, {"stream", "empty"});
  ExpectError(upload({place(1)}), grpc::StatusCode::INVALID_ARGUMENT, {"first message", "header"});
  ExpectError(upload({header("bad/route", "r")}), grpc::StatusCode::INVALID_ARGUMENT,
              {"header.route_id"});
  ExpectError(upload({header("r", "")}), grpc::StatusCode::INVALID_ARGUMENT, {"header.run_name"});
  ExpectError(upload({header("..", "r")}), grpc::StatusCode::INVALID_ARGUMENT, {"header.route_id"});
  ExpectError(upload({header("fresh", "r")}), grpc::StatusCode::INVALID_ARGUMENT, {"places", "none"});
  ExpectError(upload({header("fresh", "r"), place(1), header("fresh", "r")}),
              grpc::StatusCode::INVALID_ARGUMENT, {"places[1]", "second header"});
  ExpectError(upload({header("fresh", "r"), place(5), place(4)}), grpc::StatusCode::INVALID_ARGUMENT,
              {"places[1].timestamp_us", "time order"});
  v1::UploadTeachRunRequest empty_place;
  empty_place.mutable_place();
  ExpectError(upload({header("fresh", "r"), empty_place}), grpc::StatusCode::INVALID_ARGUMENT,
              {"places[0]", "scan or embedding"});
  v1::UploadTeachRunRequest bad_pose = place(1);
  bad_pose.mutable_place()->mutable_pose()->set_x_m(std::nan(""));
  ExpectError(upload({header("fresh", "r"), bad_pose}), grpc::StatusCode::INVALID_ARGUMENT,
              {"places[0].pose"});

  // Appending embeddings of another model to route-a.
  v1::UploadTeachRunRequest foreign;
  v1::Embedding* e = foreign.mutable_place()->mutable_embedding();
  *e = GoodEmbedding();
  e->set_model_id("another-model");
  ExpectError(upload({header("route-a", "run-x"), foreign}), grpc::StatusCode::FAILED_PRECONDITION,
              {"places[0].embedding.model_id", "another-model"});
  // None of the above created a route.
  v1::ListRoutesResponse listed;
  ASSERT_TRUE(server_->map().ListRoutes(Context().get(), {}, &listed).ok());
  EXPECT_EQ(listed.routes_size(), 1);
}

TEST_F(BadInputTest, PrecomputedEmbeddingsMakeARoute) {
  auto context = Context();
  v1::UploadTeachRunResponse response;
  auto writer = server_->map().UploadTeachRun(context.get(), &response);
  v1::UploadTeachRunRequest header;
  header.mutable_header()->set_route_id("from-embeddings");
  header.mutable_header()->set_run_name("r");
  writer->Write(header);
  for (int i = 0; i < 5; ++i) {
    v1::EmbedRequest request;
    *request.add_scans() = MakeScan(i, PlaceTime(i));
    v1::EmbedResponse embedded;
    ASSERT_TRUE(server_->embedding().Embed(Context().get(), request, &embedded).ok());
    v1::UploadTeachRunRequest m;
    *m.mutable_place()->mutable_embedding() = embedded.embeddings(0);
    writer->Write(m);
  }
  writer->WritesDone();
  ASSERT_TRUE(writer->Finish().ok());
  EXPECT_EQ(response.route().num_places(), 5u);
  v1::LocalizeResponse answer;
  ASSERT_TRUE(server_->map().LocalizeScan(Context().get(), LocalizeScanRequest("from-embeddings", 2), &answer).ok());
  EXPECT_EQ(answer.candidates(0).place_index(), 2u);
  v1::DeleteRouteRequest del;
  del.set_route_id("from-embeddings");
  v1::DeleteRouteResponse deleted;
  ASSERT_TRUE(server_->map().DeleteRoute(Context().get(), del, &deleted).ok());
}

}  // namespace
}  // namespace radarplace::server::testing
