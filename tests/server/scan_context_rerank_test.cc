// Scan Context in the services: the descriptor the embedding service attaches, the map
// service's checks, the localizer's re-ranking, and the whole path from uploaded scans to
// a re-ranked, persisted route.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "lib/baseline/scan_context.h"
#include "server/localizer.h"
#include "server/scan_context_descriptor.h"
#include "tests/server/test_support.h"

namespace radarplace::server::testing {
namespace {

constexpr int kAzimuths = 240;  // Scan Context needs at least its 120 sectors

// A scene of bright walls at seeded bearings and ranges, `bins` × 0.5 m, its rows
// rolled by `roll` azimuths (the same scene seen at another heading).
v1::PolarScan Scene(uint32_t seed, int roll = 0, int bins = 400) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> az(0, kAzimuths - 1), bin(10, 160), width(4, 24);
  std::string power(static_cast<size_t>(kAzimuths) * bins, '\0');
  for (int wall = 0; wall < 14; ++wall) {
    const int a0 = az(rng), b = bin(rng), w = width(rng);
    for (int a = a0; a < a0 + w; ++a) {
      const int row = (a + roll) % kAzimuths;
      for (int k = 0; k < 8; ++k) power[static_cast<size_t>(row) * bins + b + k] = char(220);
    }
  }
  v1::PolarScan scan;
  scan.set_num_azimuths(kAzimuths);
  scan.set_num_bins(bins);
  scan.set_range_resolution_m(0.5);
  scan.set_power(power);
  return scan;
}

// The services' descriptor shape, to 80 m.
baseline::ScanContextOptions To80m() {
  baseline::ScanContextOptions o = baseline::ServiceScanContextOptions(64, 2.0);
  o.max_range_m = 80.0;
  return o;
}

v1::ScanContextDescriptor Describe(const v1::PolarScan& scan) {
  auto d = DescribePolarScan(scan, To80m());
  EXPECT_TRUE(d.ok()) << d.status();
  return *d;
}

TEST(ScanContextDescriptorTest, ACroppedScanDescribesAsTheWholeOne) {
  const v1::PolarScan whole = Scene(1);
  v1::PolarScan cropped = whole;
  const int keep = 170;  // 85 m of 200 m: past the 80 m range described
  std::string power;
  for (int a = 0; a < kAzimuths; ++a) power += whole.power().substr(size_t(a) * 400, keep);
  cropped.set_num_bins(keep);
  cropped.set_power(power);
  const v1::ScanContextDescriptor a = Describe(whole), b = Describe(cropped);
  EXPECT_EQ(a.rings(), 40u);
  EXPECT_EQ(a.sectors(), 120u);
  EXPECT_DOUBLE_EQ(a.max_range_m(), 80.0);
  EXPECT_EQ(a.cells().size(), 40u * 120u);
  EXPECT_EQ(a.cells(), b.cells());
}

// As the network reads them: the flags do not blank the rows.
TEST(ScanContextDescriptorTest, InvalidRowsAreDescribedAsRecorded) {
  v1::PolarScan scan = Scene(2);
  v1::PolarScan blanked = scan;
  std::string valid(kAzimuths, char(255));
  std::string power = scan.power();
  for (int a = 0; a < 8; ++a) {  // sectors 0..3, two rows each
    valid[a] = 0;
    std::fill(power.begin() + a * 400, power.begin() + (a + 1) * 400, '\0');
  }
  v1::PolarScan flagged = scan;
  flagged.set_valid(valid);
  blanked.set_power(power);
  EXPECT_EQ(Describe(flagged).cells(), Describe(scan).cells());
  EXPECT_NE(Describe(flagged).cells(), Describe(blanked).cells());
}

TEST(ScanContextDescriptorTest, ChecksNameTheFieldAndWhatIsWrong) {
  v1::ScanContextDescriptor d = Describe(Scene(3));
  EXPECT_TRUE(CheckScanContext(d, "places[4].embedding.scan_context").ok());
  v1::ScanContextDescriptor short_cells = d;
  short_cells.mutable_cells()->pop_back();
  absl::Status s = CheckScanContext(short_cells, "places[4].embedding.scan_context");
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("places[4].embedding.scan_context.cells: expected 40 × 120 bytes, got 4799"),
            std::string::npos)
      << s.message();
  v1::ScanContextDescriptor no_rings = d;
  no_rings.set_rings(0);
  EXPECT_NE(CheckScanContext(no_rings, "q").message().find("q.rings/sectors"), std::string::npos);
  v1::ScanContextDescriptor huge = d;
  huge.set_rings(1000);
  huge.set_sectors(1000);
  EXPECT_NE(CheckScanContext(huge, "q").message().find("at most 60000"), std::string::npos);
  v1::ScanContextDescriptor bad_range = d;
  bad_range.set_max_range_m(NAN);
  EXPECT_NE(CheckScanContext(bad_range, "q").message().find("q.max_range_m"), std::string::npos);
  // Too coarse a scan has no descriptor (and is then not re-ranked).
  v1::PolarScan coarse = MakePolarScan(0, 1);  // 64 azimuths
  EXPECT_FALSE(DescribePolarScan(coarse, To80m()).ok());
}

TEST(ScanContextDescriptorTest, StoredBytesKeepTheDistance) {
  const v1::PolarScan a = Scene(4), b = Scene(5), a_turned = Scene(4, 60);
  radar::PolarScan pa = radar::MakeEmptyScan(kAzimuths, 400, 0.5);
  radar::PolarScan pb = pa;
  std::copy(a.power().begin(), a.power().end(), pa.power.begin());
  std::copy(b.power().begin(), b.power().end(), pb.power.begin());
  baseline::ScanContextOptions o;
  o.max_range_m = 80.0;
  const float exact = baseline::ScanContextDistance(*baseline::MakeScanContext(pa, o),
                                                    *baseline::MakeScanContext(pb, o))
                          .distance;
  const float stored = baseline::ScanContextDistance(*DecodeScanContext(Describe(a)),
                                                     *DecodeScanContext(Describe(b)))
                           .distance;
  EXPECT_NEAR(stored, exact, 2e-3);
  EXPECT_LT(baseline::ScanContextDistance(*DecodeScanContext(Describe(a)),
                                          *DecodeScanContext(Describe(a_turned)))
                .distance,
            0.02f);
  v1::ScanContextDescriptor other_range = Describe(a);
  EXPECT_TRUE(ComparableScanContexts(other_range, Describe(b)));
  other_range.set_max_range_m(60);
  EXPECT_FALSE(ComparableScanContexts(other_range, Describe(b)));
}

// Two places: 0 is nearer by KL but another scene, 1 is the query's scene turned.
RouteSnapshot LookAlikeRoute(bool with_descriptors) {
  auto index = std::make_shared<place::RouteIndex>(2);
  for (int i = 0; i < 2; ++i) {
    place::Place p;
    p.mean = i == 0 ? std::vector<float>{1.0f, 0.0f} : std::vector<float>{0.995f, 0.0998f};
    p.variance = {1e-2f, 1e-2f};
    p.timestamp_us = i;
    p.run = "teach";
    if (with_descriptors) p.scan_context = Describe(i == 0 ? Scene(7) : Scene(6, 90)).SerializeAsString();
    EXPECT_TRUE(index->Add(std::move(p)).ok());
  }
  RouteSnapshot route;
  route.info.set_route_id("r");
  route.info.set_model_id("m1");
  route.info.set_dim(2);
  route.index = index;
  return route;
}

v1::Embedding QueryFamily(bool with_descriptor) {
  v1::Embedding q;
  q.set_model_id("m1");
  // Nearer place 0 than place 1, but not on it (a distance of 0 stays 0 whatever it is
  // multiplied by).
  q.add_mean(0.9997f);
  q.add_mean(0.0245f);
  q.add_variance(1e-2f);
  q.add_variance(1e-2f);
  if (with_descriptor) *q.mutable_scan_context() = Describe(Scene(6));
  return q;
}

TEST(ScanContextRerankTest, TheQuerysSceneOvertakesANearerLookAlike) {
  const RouteSnapshot route = LookAlikeRoute(true);
  const ScanContextRerank on{10, 16};
  auto off = LocalizeFamily(route, {QueryFamily(true)}, 2, 10, {}, place::Rerank::kKl, {});
  auto reranked = LocalizeFamily(route, {QueryFamily(true)}, 2, 10, {}, place::Rerank::kKl, on);
  ASSERT_TRUE(off.ok() && reranked.ok()) << reranked.status();
  EXPECT_EQ(off->candidates(0).place_index(), 0u);
  EXPECT_FALSE(off->candidates(0).scan_context_compared());
  ASSERT_EQ(reranked->candidates_size(), 2);
  EXPECT_EQ(reranked->candidates(0).place_index(), 1u);
  EXPECT_EQ(reranked->candidates(0).rank(), 0u);
  ASSERT_TRUE(reranked->candidates(0).scan_context_compared());
  ASSERT_TRUE(reranked->candidates(1).scan_context_compared());
  EXPECT_LT(reranked->candidates(0).scan_context_distance(), 0.02);
  EXPECT_GT(reranked->candidates(1).scan_context_distance(), 0.1);
  // The reported distances are the families' own, whatever the order.
  EXPECT_GT(reranked->candidates(0).kl_divergence(), 5 * reranked->candidates(1).kl_divergence());
  // top_k 1 still takes its one candidate from the re-ranked shortlist.
  auto one = LocalizeFamily(route, {QueryFamily(true)}, 1, 10, {}, place::Rerank::kKl, on);
  ASSERT_TRUE(one.ok());
  ASSERT_EQ(one->candidates_size(), 1);
  EXPECT_EQ(one->candidates(0).place_index(), 1u);
  // A shortlist of one place cannot reach the second.
  auto short_list = LocalizeFamily(route, {QueryFamily(true)}, 2, 10, {}, place::Rerank::kKl,
                                   ScanContextRerank{1, 16});
  ASSERT_TRUE(short_list.ok());
  EXPECT_EQ(short_list->candidates(0).place_index(), 0u);
}

TEST(ScanContextRerankTest, WithoutDescriptorsTheOrderStands) {
  const ScanContextRerank on{10, 16};
  // A query without one (Cartesian input, a family sent bare).
  auto bare_query = LocalizeFamily(LookAlikeRoute(true), {QueryFamily(false)}, 2, 10, {},
                                   place::Rerank::kKl, on);
  ASSERT_TRUE(bare_query.ok());
  EXPECT_EQ(bare_query->candidates(0).place_index(), 0u);
  EXPECT_FALSE(bare_query->candidates(0).scan_context_compared());
  // Places without them all count as the largest distance: the order stands.
  auto bare_places = LocalizeFamily(LookAlikeRoute(false), {QueryFamily(true)}, 2, 10, {},
                                    place::Rerank::kKl, on);
  ASSERT_TRUE(bare_places.ok());
  EXPECT_EQ(bare_places->candidates(0).place_index(), 0u);
  EXPECT_FALSE(bare_places->candidates(0).scan_context_compared());
}

// Uploads `scenes` as a teach run of polar scans, one place each, 10 m apart.
grpc::Status UploadScenes(TestServer& t, const std::vector<v1::PolarScan>& scenes) {
  v1::UploadTeachRunResponse response;
  auto context = Context();
  auto writer = t.map().UploadTeachRun(context.get(), &response);
  v1::UploadTeachRunRequest header;
  header.mutable_header()->set_route_id("scenes");
  header.mutable_header()->set_run_name("teach");
  writer->Write(header);
  for (size_t i = 0; i < scenes.size(); ++i) {
    v1::UploadTeachRunRequest message;
    message.mutable_place()->mutable_pose()->set_x_m(10.0 * i);
    v1::PolarScan scan = scenes[i];
    scan.set_timestamp_us(PlaceTime(static_cast<int>(i)));
    *message.mutable_place()->mutable_scan()->mutable_polar() = scan;
    writer->Write(message);
  }
  writer->WritesDone();
  return writer->Finish();
}

TEST(ScanContextRerankTest, UploadedScansCarryDescriptorsThroughARestart) {
  std::vector<v1::PolarScan> scenes;
  for (uint32_t s = 0; s < 6; ++s) scenes.push_back(Scene(20 + s));
  TestServerOptions options;
  options.data_dir = MakeTempDir("scan-context-routes");
  v1::LocalizeRequest request;
  request.set_route_id("scenes");
  request.set_top_k(3);
  *request.mutable_scan()->mutable_polar() = Scene(23, 30);  // scene 3, turned
  request.mutable_scan()->mutable_polar()->set_timestamp_us(PlaceTime(50));
  {
    auto t = TestServer::Start(options);
    ASSERT_NE(t, nullptr);
    ASSERT_TRUE(UploadScenes(*t, scenes).ok());
    // The embedding service attaches the descriptor to the as-driven family only.
    v1::EmbedRequest embed;
    *embed.add_scans() = request.scan();
    embed.set_headings(2);
    v1::EmbedResponse embedded;
    ASSERT_TRUE(t->embedding().Embed(Context().get(), embed, &embedded).ok());
    ASSERT_EQ(embedded.embeddings_size(), 2);
    EXPECT_TRUE(embedded.embeddings(0).has_scan_context());
    EXPECT_FALSE(embedded.embeddings(1).has_scan_context());
  }
  auto t = TestServer::Start(options);  // the route as loaded back from disk
  ASSERT_NE(t, nullptr);
  v1::LocalizeResponse answer;
  ASSERT_TRUE(t->map().LocalizeScan(Context().get(), request, &answer).ok());
  ASSERT_EQ(answer.candidates_size(), 3);
  for (const v1::Candidate& c : answer.candidates()) {
    ASSERT_TRUE(c.scan_context_compared()) << c.place_index();
  }
  // Scene 3 seen turned: Scan Context aligns it at once.
  auto found = std::find_if(answer.candidates().begin(), answer.candidates().end(),
                            [](const v1::Candidate& c) { return c.place_index() == 3; });
  ASSERT_NE(found, answer.candidates().end());
  EXPECT_LT(found->scan_context_distance(), 0.05);

  // A query family with a malformed descriptor is refused, naming it.
  v1::LocalizeRequest bad;
  bad.set_route_id("scenes");
  v1::EmbedRequest embed;
  *embed.add_scans() = request.scan();
  v1::EmbedResponse embedded;
  ASSERT_TRUE(t->embedding().Embed(Context().get(), embed, &embedded).ok());
  *bad.mutable_embedding() = embedded.embeddings(0);
  bad.mutable_embedding()->mutable_scan_context()->set_sectors(7);
  v1::LocalizeResponse refused;
  const grpc::Status s = t->map().LocalizeScan(Context().get(), bad, &refused);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(s.error_message().find("embedding.scan_context.cells"), std::string::npos)
      << s.error_message();
}

TEST(ScanContextRerankTest, TheServerCanTurnItOff) {
  TestServerOptions options;
  options.scan_context_rerank.candidates = 0;
  auto t = TestServer::Start(options);
  ASSERT_NE(t, nullptr);
  ASSERT_TRUE(UploadScenes(*t, {Scene(30), Scene(31), Scene(32)}).ok());
  v1::LocalizeRequest request;
  request.set_route_id("scenes");
  *request.mutable_scan()->mutable_polar() = Scene(31);
  v1::LocalizeResponse answer;
  ASSERT_TRUE(t->map().LocalizeScan(Context().get(), request, &answer).ok());
  ASSERT_GT(answer.candidates_size(), 0);
  EXPECT_FALSE(answer.candidates(0).scan_context_compared());
}

}  // namespace
}  // namespace radarplace::server::testing
