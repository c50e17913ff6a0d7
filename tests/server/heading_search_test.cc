// Heading search through the services: EmbedRequest.headings returns each scan's
// families at the turned headings, and a map service whose model asks for 2 headings
// finds a place from a scan taken facing the other way, saying so in the candidate.
#include <gtest/gtest.h>

#include <string>

#include "lib/radar/cartesian.h"
#include "lib/radar/quarter_turn.h"
#include "tests/server/test_support.h"

namespace radarplace::server::testing {
namespace {

// Place `place`'s scan as seen facing the other way: every azimuth row moved by half
// a turn.
v1::LocalizeRequest ReversedRequest(const std::string& route_id, int place) {
  v1::LocalizeRequest request = LocalizeScanRequest(route_id, place);
  v1::PolarScan* polar = request.mutable_scan()->mutable_polar();
  const std::string power = polar->power();
  const size_t row = kTestBins, half = static_cast<size_t>(kTestAzimuths / 2) * row;
  polar->set_power(power.substr(half) + power.substr(0, half));
  return request;
}

TEST(HeadingSearchTest, EmbedReturnsEveryHeadingScanMajor) {
  auto t = TestServer::Start();
  ASSERT_NE(t, nullptr);
  v1::EmbedRequest request;
  *request.add_scans() = MakeScan(4, 123);
  *request.add_scans() = MakeScan(5, 456);
  request.set_headings(2);
  v1::EmbedResponse response;
  ASSERT_TRUE(t->embedding().Embed(Context().get(), request, &response).ok());
  ASSERT_EQ(response.embeddings_size(), 4);
  for (int k = 0; k < 4; ++k) {
    EXPECT_EQ(response.embeddings(k).quarter_turns(), k % 2 == 0 ? 0u : 2u) << k;
    EXPECT_EQ(response.embeddings(k).timestamp_us(), k < 2 ? 123 : 456) << k;
  }
  // The turned family is the model's family of the turned image.
  radar::CartesianGeometry geometry{64, 2.0};
  radar::PolarToCartesian converter(geometry, kTestAzimuths, kTestBins, kTestResolution);
  std::vector<float> image(64 * 64), turned(64 * 64);
  const v1::PolarScan polar = MakePolarScan(4, 123);
  converter.Convert(reinterpret_cast<const uint8_t*>(polar.power().data()), kTestBins, image.data());
  radar::TurnQuarters(image.data(), 64, 2, turned.data());
  FakeEmbedder reference;
  auto family = reference.Embed(turned.data(), 1, {});
  ASSERT_TRUE(family.ok());
  for (int i = 0; i < 32; ++i) {
    EXPECT_FLOAT_EQ(response.embeddings(1).mean(i), (*family)[0].mean[i]) << i;
  }
  // Without headings: one family per scan, as before.
  request.clear_headings();
  ASSERT_TRUE(t->embedding().Embed(Context().get(), request, &response).ok());
  ASSERT_EQ(response.embeddings_size(), 2);
  EXPECT_EQ(response.embeddings(1).quarter_turns(), 0u);

  request.set_headings(3);
  grpc::Status bad = t->embedding().Embed(Context().get(), request, &response);
  EXPECT_EQ(bad.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(bad.error_message().find("headings"), std::string::npos) << bad.error_message();
}

TEST(HeadingSearchTest, MapServiceFindsAReversedScanAtTheModelsHeadings) {
  TestServerOptions two;
  two.embedder.query_headings = 2;
  auto t = TestServer::Start(two);
  ASSERT_NE(t, nullptr);
  v1::ModelInfo info;
  ASSERT_TRUE(t->embedding().GetModelInfo(Context().get(), {}, &info).ok());
  EXPECT_EQ(info.query_headings(), 2u);
  ASSERT_TRUE(UploadScans(t->map(), {}).ok());

  v1::LocalizeResponse answer;
  ASSERT_TRUE(t->map().LocalizeScan(Context().get(), ReversedRequest("route-a", 7), &answer).ok());
  ASSERT_GT(answer.candidates_size(), 0);
  EXPECT_EQ(answer.candidates(0).place_index(), 7u);
  EXPECT_EQ(answer.candidates(0).query_quarter_turns(), 2u);
  EXPECT_NEAR(answer.candidates(0).cosine_distance(), 0.0, 1e-4);
  for (int r = 1; r < answer.candidates_size(); ++r) {
    EXPECT_NE(answer.candidates(r).place_index(), 7u) << "a place is listed once";
  }
  // As driven, the same place is found at heading 0.
  ASSERT_TRUE(t->map().LocalizeScan(Context().get(), LocalizeScanRequest("route-a", 7), &answer).ok());
  EXPECT_EQ(answer.candidates(0).place_index(), 7u);
  EXPECT_EQ(answer.candidates(0).query_quarter_turns(), 0u);

  // A model that asks for one heading never tries the turn.
  auto one = TestServer::Start();
  ASSERT_NE(one, nullptr);
  ASSERT_TRUE(UploadScans(one->map(), {}).ok());
  ASSERT_TRUE(one->map().LocalizeScan(Context().get(), ReversedRequest("route-a", 7), &answer).ok());
  for (const v1::Candidate& c : answer.candidates()) EXPECT_EQ(c.query_quarter_turns(), 0u);
  EXPECT_GT(answer.candidates(0).cosine_distance(), 1e-3);
}

}  // namespace
}  // namespace radarplace::server::testing
