// Regression tests for input that once harmed a map server: finite but huge families
// (accepted, then NaN/inf distances, then a server that would not restart), a
// corrupt route keeping every route offline, route ids too long to echo, and scan
// geometry the decoder used to take (a near-zero range resolution, unevenly spaced
// azimuths, ignored validity flags).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "tests/server/test_support.h"

namespace fs = std::filesystem;

namespace radarplace::server::testing {
namespace {

void ExpectError(const grpc::Status& status, grpc::StatusCode code,
                 std::initializer_list<const char*> fragments) {
  EXPECT_EQ(status.error_code(), code) << status.error_message();
  for (const char* fragment : fragments) {
    EXPECT_NE(status.error_message().find(fragment), std::string::npos)
        << "\"" << status.error_message() << "\" lacks \"" << fragment << "\"";
  }
}

v1::Embedding Embedded(TestServer& t, const v1::Scan& scan) {
  v1::EmbedRequest request;
  *request.add_scans() = scan;
  v1::EmbedResponse response;
  EXPECT_TRUE(t.embedding().Embed(Context().get(), request, &response).ok());
  return response.embeddings(0);
}

// Uploads precomputed families (place i = `families[i]`) as run `run` of `route`.
grpc::Status UploadFamilies(TestServer& t, const std::string& route, const std::string& run,
                            const std::vector<v1::Embedding>& families) {
  auto context = Context();
  v1::UploadTeachRunResponse response;
  auto writer = t.map().UploadTeachRun(context.get(), &response);
  v1::UploadTeachRunRequest header;
  header.mutable_header()->set_route_id(route);
  header.mutable_header()->set_run_name(run);
  writer->Write(header);
  for (const v1::Embedding& e : families) {
    v1::UploadTeachRunRequest m;
    *m.mutable_place()->mutable_embedding() = e;
    if (!writer->Write(m)) break;
  }
  writer->WritesDone();
  return writer->Finish();
}

TEST(HostileInputTest, HugeFamiliesAreRefusedAndTheServerStillRestarts) {
  const std::string data_dir = MakeTempDir("huge");
  TestServerOptions options;
  options.data_dir = data_dir;
  v1::Embedding good;
  {
    auto t = TestServer::Start(options);
    ASSERT_NE(t, nullptr);
    ASSERT_TRUE(UploadScans(t->map(), {}).ok());
    good = Embedded(*t, MakeScan(3, PlaceTime(3)));
    for (float huge : {3e38f, 1e18f, 2.0f}) {
      SCOPED_TRACE(huge);
      std::vector<v1::Embedding> families(3, good);
      for (int k = 0; k < families[1].mean_size(); ++k) families[1].set_mean(k, huge);
      ExpectError(UploadFamilies(*t, "route-a", "huge", families),
                  grpc::StatusCode::INVALID_ARGUMENT, {"places[1]", "mean"});
      ExpectError(UploadFamilies(*t, "fresh", "huge", families),
                  grpc::StatusCode::INVALID_ARGUMENT, {"mean"});
      // As a query: refused, not answered with inf or NaN.
      v1::LocalizeRequest query;
      query.set_route_id("route-a");
      *query.mutable_embedding() = families[1];
      v1::LocalizeResponse answer;
      ExpectError(t->map().LocalizeScan(Context().get(), query, &answer),
                  grpc::StatusCode::INVALID_ARGUMENT, {"embedding", "mean"});
    }
    // Variances that are finite but impossible for a family of unit vectors.
    std::vector<v1::Embedding> families(2, good);
    families[0].set_variance(5, 1e30f);
    ExpectError(UploadFamilies(*t, "route-a", "wide", families),
                grpc::StatusCode::INVALID_ARGUMENT, {"variance[5]"});
    v1::GetRouteRequest get;
    get.set_route_id("route-a");
    v1::RouteInfo info;
    ASSERT_TRUE(t->map().GetRoute(Context().get(), get, &info).ok());
    EXPECT_EQ(info.version(), 1u);
    EXPECT_EQ(info.runs_size(), 1);
  }
  // The server starts again and every distance it returns is finite.
  auto t = TestServer::Start(options);
  ASSERT_NE(t, nullptr);
  v1::LocalizeResponse answer;
  ASSERT_TRUE(t->map().LocalizeScan(Context().get(), LocalizeScanRequest("route-a", 7, 20, 20), &answer).ok());
  for (const v1::Candidate& c : answer.candidates()) {
    EXPECT_TRUE(std::isfinite(c.kl_divergence()) && std::isfinite(c.cosine_distance()));
  }
}

TEST(HostileInputTest, ACorruptRouteIsReportedWhileTheOthersServe) {
  const std::string data_dir = MakeTempDir("quarantine");
  TestServerOptions options;
  options.data_dir = data_dir;
  {
    auto t = TestServer::Start(options);
    ASSERT_NE(t, nullptr);
    ASSERT_TRUE(UploadScans(t->map(), {}).ok());
    UploadSpec b;
    b.route_id = "route-b";
    ASSERT_TRUE(UploadScans(t->map(), b).ok());
  }
  std::ofstream(fs::path(data_dir) / "routes/route-b/v00000001/index.bin", std::ios::trunc) << "x";
  auto t = TestServer::Start(options);
  ASSERT_NE(t, nullptr) << "one corrupt route must not keep the server down";
  v1::ListRoutesResponse listed;
  ASSERT_TRUE(t->map().ListRoutes(Context().get(), {}, &listed).ok());
  ASSERT_EQ(listed.routes_size(), 1);
  EXPECT_EQ(listed.routes(0).route_id(), "route-a");
  ASSERT_EQ(listed.unavailable_size(), 1);
  EXPECT_EQ(listed.unavailable(0).route_id(), "route-b");
  EXPECT_NE(listed.unavailable(0).reason().find("index.bin"), std::string::npos);
  v1::LocalizeResponse answer;
  EXPECT_TRUE(t->map().LocalizeScan(Context().get(), LocalizeScanRequest("route-a", 7), &answer).ok());
  ExpectError(t->map().LocalizeScan(Context().get(), LocalizeScanRequest("route-b", 7), &answer),
              grpc::StatusCode::UNAVAILABLE, {"route-b", "unavailable", "index.bin"});
  UploadSpec append;
  append.route_id = "route-b";
  append.run_name = "run-2";
  ExpectError(UploadScans(t->map(), append), grpc::StatusCode::FAILED_PRECONDITION,
              {"route-b", "unavailable"});
}

TEST(HostileInputTest, LongRouteIdsAreQuotedShort) {
  auto t = TestServer::Start();
  ASSERT_NE(t, nullptr);
  const std::string id(10000, 'r');
  v1::LocalizeResponse answer;
  grpc::Status status = t->map().LocalizeScan(Context().get(), LocalizeScanRequest(id, 1), &answer);
  ExpectError(status, grpc::StatusCode::NOT_FOUND, {"route_id", "10000 bytes"});
  EXPECT_LT(status.error_message().size(), 200u);
  v1::GetRouteRequest get;
  get.set_route_id(id);
  v1::RouteInfo info;
  EXPECT_EQ(t->map().GetRoute(Context().get(), get, &info).error_code(), grpc::StatusCode::NOT_FOUND);
  // A long model id in a query family is cut too.
  v1::Embedding e = Embedded(*t, MakeScan(1, 1));
  ASSERT_TRUE(UploadScans(t->map(), {}).ok());
  e.set_model_id(std::string(20000, 'm'));
  v1::LocalizeRequest query;
  query.set_route_id("route-a");
  *query.mutable_embedding() = e;
  status = t->map().LocalizeScan(Context().get(), query, &answer);
  ExpectError(status, grpc::StatusCode::FAILED_PRECONDITION, {"model_id", "20000 bytes"});
  EXPECT_LT(status.error_message().size(), 400u);
}

TEST(HostileInputTest, ScanGeometryIsChecked) {
  auto t = TestServer::Start();
  ASSERT_NE(t, nullptr);
  auto embed = [&](const v1::Scan& scan, v1::EmbedResponse* response) {
    v1::EmbedRequest request;
    *request.add_scans() = scan;
    return t->embedding().Embed(Context().get(), request, response);
  };
  v1::EmbedResponse response;
  for (double res : {1e-9, 1e-300, 5e-4, 101.0}) {
    v1::Scan scan = MakeScan(1, 1);
    scan.mutable_polar()->set_range_resolution_m(res);
    ExpectError(embed(scan, &response), grpc::StatusCode::INVALID_ARGUMENT,
                {"scans[0].polar.range_resolution_m"});
  }
  // Increasing but not evenly spaced: one gap of 1.5 steps.
  v1::Scan uneven = MakeScan(1, 1);
  const double step = 2 * M_PI / kTestAzimuths;
  for (int a = 0; a < kTestAzimuths; ++a) {
    uneven.mutable_polar()->add_azimuths_rad(step * a * 0.99 + (a >= 10 ? 0.5 * step : 0.0));
  }
  ExpectError(embed(uneven, &response), grpc::StatusCode::INVALID_ARGUMENT,
              {"azimuths_rad[10]", "evenly spaced"});
  // Small jitter is within the tolerance.
  v1::Scan jitter = MakeScan(1, 1);
  for (int a = 0; a < kTestAzimuths; ++a) {
    jitter.mutable_polar()->add_azimuths_rad(step * (a + (a % 2 == 0 ? 0.01 : -0.01)) + 0.02);
  }
  EXPECT_TRUE(embed(jitter, &response).ok());

  // Validity flags: all invalid is refused; rows flagged invalid embed as recorded, as
  // the offline tools and the client's Cartesian conversion read them.
  v1::Scan none = MakeScan(1, 1);
  none.mutable_polar()->set_valid(std::string(kTestAzimuths, '\0'));
  ExpectError(embed(none, &response), grpc::StatusCode::INVALID_ARGUMENT,
              {"valid", "every azimuth row"});
  v1::Scan flagged = MakeScan(1, 1);
  std::string valid(kTestAzimuths, '\1');
  v1::Scan zeroed = flagged;
  std::string power = zeroed.polar().power();
  for (int a = 0; a < kTestAzimuths / 2; ++a) {
    valid[a] = '\0';
    std::fill_n(power.begin() + static_cast<size_t>(a) * kTestBins, kTestBins, '\0');
  }
  flagged.mutable_polar()->set_valid(valid);
  zeroed.mutable_polar()->set_power(power);
  v1::EmbedResponse from_flagged, from_zeroed, from_all;
  ASSERT_TRUE(embed(flagged, &from_flagged).ok());
  ASSERT_TRUE(embed(zeroed, &from_zeroed).ok());
  ASSERT_TRUE(embed(MakeScan(1, 1), &from_all).ok());
  double differs = 0;
  for (int k = 0; k < from_flagged.embeddings(0).mean_size(); ++k) {
    EXPECT_FLOAT_EQ(from_flagged.embeddings(0).mean(k), from_all.embeddings(0).mean(k)) << k;
    differs += std::fabs(from_flagged.embeddings(0).mean(k) - from_zeroed.embeddings(0).mean(k));
  }
  // The zeroed scan is another scan: this is what tells "as recorded" from "blanked".
  EXPECT_GT(differs, 1e-3);
}

}  // namespace
}  // namespace radarplace::server::testing
