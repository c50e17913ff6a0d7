// Query search through the services: EmbedRequest.headings returns each scan's
// families at the turned headings and lateral_search_m each heading's sideways views;
// a map service whose model asks for them finds a place from a scan taken facing the
// other way or from a lane to the side, saying so in the candidate.
#include <gtest/gtest.h>

#include <string>

#include "lib/radar/cartesian.h"
#include "lib/radar/image_shift.h"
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

// The Cartesian image the test servers' model sees for place `place`'s scan.
std::vector<float> PlaceImage(int place) {
  radar::CartesianGeometry geometry{64, 2.0};
  radar::PolarToCartesian converter(geometry, kTestAzimuths, kTestBins, kTestResolution);
  std::vector<float> image(64 * 64);
  const v1::PolarScan polar = MakePolarScan(place, PlaceTime(place));
  converter.Convert(reinterpret_cast<const uint8_t*>(polar.power().data()), kTestBins, image.data());
  return image;
}

// An EmbedRequest for places 4 and 5 at `headings`.
v1::EmbedRequest TwoScans(uint32_t headings) {
  v1::EmbedRequest request;
  *request.add_scans() = MakeScan(4, PlaceTime(4));
  *request.add_scans() = MakeScan(5, PlaceTime(5));
  request.set_headings(headings);
  return request;
}

TEST(QuerySearchTest, EmbedReturnsEveryHeadingScanMajor) {
  auto t = TestServer::Start();
  ASSERT_NE(t, nullptr);
  v1::EmbedRequest request = TwoScans(2);
  v1::EmbedResponse response;
  ASSERT_TRUE(t->embedding().Embed(Context().get(), request, &response).ok());
  ASSERT_EQ(response.embeddings_size(), 4);
  for (int k = 0; k < 4; ++k) {
    EXPECT_EQ(response.embeddings(k).quarter_turns(), k % 2 == 0 ? 0u : 2u) << k;
    EXPECT_EQ(response.embeddings(k).timestamp_us(), PlaceTime(k < 2 ? 4 : 5)) << k;
  }
  // The turned family is the model's family of the turned image.
  const std::vector<float> image = PlaceImage(4);
  std::vector<float> turned(64 * 64);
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

TEST(QuerySearchTest, MapServiceFindsAReversedScanAtTheModelsHeadings) {
  TestServerOptions two;
  two.embedder.query_headings = 2;
  auto t = TestServer::Start(two);
  ASSERT_NE(t, nullptr);
  v1::ModelInfo info;
  ASSERT_TRUE(t->embedding().GetModelInfo(Context().get(), {}, &info).ok());
  EXPECT_EQ(info.query_headings(), 2u);
  EXPECT_EQ(info.families(), "sampled");  // the model's default families, reported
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

TEST(QuerySearchTest, EmbedReturnsEachHeadingsSidewaysViews) {
  auto t = TestServer::Start();
  ASSERT_NE(t, nullptr);
  v1::EmbedRequest request = TwoScans(2);
  request.set_lateral_search_m(5.0);  // 2.5 pixels of 2 m: rounds to 3, rendered as 6 m
  v1::EmbedResponse response;
  ASSERT_TRUE(t->embedding().Embed(Context().get(), request, &response).ok());
  ASSERT_EQ(response.embeddings_size(), 12);  // 2 scans × 2 headings × (as turned, right, left)
  const double offsets[] = {0, 6, -6};
  for (int k = 0; k < 12; ++k) {
    const int v = k % 6;
    EXPECT_EQ(response.embeddings(k).quarter_turns(), v < 3 ? 0u : 2u) << k;
    EXPECT_DOUBLE_EQ(response.embeddings(k).lateral_offset_m(), offsets[v % 3]) << k;
    EXPECT_EQ(response.embeddings(k).timestamp_us(), PlaceTime(k < 6 ? 4 : 5)) << k;
  }
  // The right-hand view of the turned scan is the model's family of that image: turned,
  // then seen from 3 pixels to the right (the scene moves 3 pixels left).
  std::vector<float> turned(64 * 64), right(64 * 64);
  const std::vector<float> image = PlaceImage(5);
  radar::TurnQuarters(image.data(), 64, 2, turned.data());
  radar::ShiftImage(turned.data(), 64, -3, 0, right.data());
  FakeEmbedder reference;
  auto family = reference.Embed(right.data(), 1, {});
  ASSERT_TRUE(family.ok());
  for (int i = 0; i < 32; ++i) {
    EXPECT_FLOAT_EQ(response.embeddings(10).mean(i), (*family)[0].mean[i]) << i;
  }

  for (double bad : {-1.0, 0.5, 64.0}) {  // negative, under a pixel, beyond half the image
    request.set_lateral_search_m(bad);
    grpc::Status s = t->embedding().Embed(Context().get(), request, &response);
    EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << bad;
    EXPECT_NE(s.error_message().find("lateral_search_m"), std::string::npos) << s.error_message();
  }
}

// Uploads place `place` of the test route as the family of its image seen from
// `right_px` pixels to the right: a teach run driven a lane to the side of the queries.
grpc::Status UploadSideways(TestServer& t, int place, int right_px) {
  std::vector<float> moved(64 * 64);
  const std::vector<float> image = PlaceImage(place);
  radar::ShiftImage(image.data(), 64, -right_px, 0, moved.data());
  auto family = t.embedder().Embed(moved.data(), 1, {});
  if (!family.ok()) return grpc::Status(grpc::StatusCode::INTERNAL, "embed");
  v1::UploadTeachRunResponse response;
  auto context = Context();
  auto writer = t.map().UploadTeachRun(context.get(), &response);
  v1::UploadTeachRunRequest header;
  header.mutable_header()->set_route_id("route-side");
  header.mutable_header()->set_run_name("side");
  writer->Write(header);
  for (int i = 0; i < 3; ++i) {  // the moved place between two others as driven
    v1::UploadTeachRunRequest message;
    v1::TeachPlace* p = message.mutable_place();
    p->mutable_pose()->set_x_m(10.0 * i);
    if (i == 1) {
      v1::Embedding* e = p->mutable_embedding();
      e->set_model_id(t.embedder().info().model_id);
      e->set_samples((*family)[0].samples);
      e->set_timestamp_us(PlaceTime(place));
      e->mutable_mean()->Assign((*family)[0].mean.begin(), (*family)[0].mean.end());
      e->mutable_variance()->Assign((*family)[0].variance.begin(), (*family)[0].variance.end());
    } else {
      *p->mutable_scan() = MakeScan(place + 5 * (i - 1), PlaceTime(place) + i);
    }
    if (!writer->Write(message)) break;
  }
  writer->WritesDone();
  return writer->Finish();
}

TEST(QuerySearchTest, MapServiceFindsAPlaceTaughtFromTheNextLane) {
  TestServerOptions lateral;
  lateral.embedder.query_headings = 2;
  lateral.embedder.query_lateral_m = 6.0;  // 3 pixels of 2 m
  auto t = TestServer::Start(lateral);
  ASSERT_NE(t, nullptr);
  v1::ModelInfo info;
  ASSERT_TRUE(t->embedding().GetModelInfo(Context().get(), {}, &info).ok());
  EXPECT_DOUBLE_EQ(info.query_lateral_search_m(), 6.0);
  ASSERT_TRUE(UploadSideways(*t, 7, 3).ok());
  v1::LocalizeResponse answer;
  ASSERT_TRUE(t->map().LocalizeScan(Context().get(), LocalizeScanRequest("route-side", 7), &answer).ok());
  ASSERT_GT(answer.candidates_size(), 0);
  EXPECT_EQ(answer.candidates(0).place_index(), 1u);
  EXPECT_DOUBLE_EQ(answer.candidates(0).query_lateral_offset_m(), 6.0);
  EXPECT_EQ(answer.candidates(0).query_quarter_turns(), 0u);
  const double found = answer.candidates(0).cosine_distance();
  EXPECT_LT(found, 1e-3);

  // The same route on a server whose model searches no lateral views sees the place
  // only as it was driven: farther, and with offset 0 on every candidate.
  TestServerOptions plain;
  plain.embedder.query_headings = 2;
  auto u = TestServer::Start(plain);
  ASSERT_NE(u, nullptr);
  ASSERT_TRUE(UploadSideways(*u, 7, 3).ok());
  ASSERT_TRUE(u->map().LocalizeScan(Context().get(), LocalizeScanRequest("route-side", 7), &answer).ok());
  ASSERT_GT(answer.candidates_size(), 0);
  for (const v1::Candidate& c : answer.candidates()) EXPECT_EQ(c.query_lateral_offset_m(), 0.0);
  double to_place = -1;
  for (const v1::Candidate& c : answer.candidates()) {
    if (c.place_index() == 1) to_place = c.cosine_distance();
  }
  EXPECT_GT(to_place, found + 1e-3);
}

}  // namespace
}  // namespace radarplace::server::testing
