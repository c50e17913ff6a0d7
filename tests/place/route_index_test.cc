#include "lib/place/route_index.h"

#include <cmath>
#include <random>
#include <thread>

#include "gtest/gtest.h"
#include "tests/common/scratch_dir.h"
#include "tests/place/place_fixtures.h"

namespace radarplace::place {
namespace {

TEST(RouteIndex, FindsItselfFirstWithZeroDistances) {
  std::mt19937 rng(7);
  RouteIndex index(16);
  std::vector<Place> places;
  for (int i = 0; i < 50; ++i) places.push_back(MakePlace(16, &rng, 1000 + i));
  ASSERT_TRUE(index.AddBatch(places).ok());
  ASSERT_EQ(index.size(), 50u);
  for (int i : {0, 17, 49}) {
    auto r = index.Search(places[i].mean.data(), places[i].variance.data(), {3, 10});
    ASSERT_TRUE(r.ok()) << r.status();
    ASSERT_EQ(r->size(), 3u);
    EXPECT_EQ((*r)[0].place_id, i);
    EXPECT_NEAR((*r)[0].kl, 0.0f, 1e-3);
    EXPECT_NEAR((*r)[0].cosine_distance, 0.0f, 1e-5);
    EXPECT_EQ((*r)[0].timestamp_us, 1000 + i);
    EXPECT_EQ((*r)[0].run, places[i].run);
    EXPECT_DOUBLE_EQ((*r)[0].pose.x, places[i].pose.x);
    EXPECT_LE((*r)[0].kl, (*r)[1].kl);
    EXPECT_LE((*r)[1].kl, (*r)[2].kl);
  }
}

TEST(RouteIndex, ReportedDistancesMatchTheReferenceFormulas) {
  std::mt19937 rng(5);
  RouteIndex index(24);
  std::vector<Place> places;
  for (int i = 0; i < 30; ++i) places.push_back(MakePlace(24, &rng, i, 1e-2f));
  places[4].variance[2] = 0;  // exercises the floor on the map side
  ASSERT_TRUE(index.AddBatch(places).ok());
  Place q = MakePlace(24, &rng, 99, 1e-2f);
  q.variance[0] = 0;  // and on the query side
  auto r = index.Search(q.mean.data(), q.variance.data(), {30, 30});
  ASSERT_TRUE(r.ok());
  ASSERT_EQ(r->size(), 30u);
  for (const Candidate& c : *r) {
    const Place& p = places[c.place_id];
    EXPECT_NEAR(c.kl, KlDivergence(q.mean.data(), q.variance.data(), p.mean.data(),
                                   p.variance.data(), 24),
                1e-3 * (1 + c.kl));
    EXPECT_NEAR(c.cosine_distance, CosineDistance(q.mean.data(), p.mean.data(), 24), 1e-5);
  }
}

TEST(RouteIndex, KlReRankingUsesStoredVariances) {
  // Two places equally close in cosine to the query; the one whose family is wide
  // explains the offset better, so KL(q‖p) prefers it while cosine ties.
  RouteIndex index(2);
  Place narrow{{0.995f, 0.0998f}, {1e-4f, 1e-4f}, 1, {}, "a", ""};
  Place wide{{0.995f, -0.0998f}, {1e-1f, 1e-1f}, 2, {}, "a", ""};
  ASSERT_TRUE(index.Add(narrow).ok());
  ASSERT_TRUE(index.Add(wide).ok());
  const float qm[] = {1.0f, 0.0f}, qv[] = {1e-4f, 1e-4f};
  auto kl = index.Search(qm, qv, {2, 2, Rerank::kKl});
  ASSERT_TRUE(kl.ok());
  EXPECT_EQ((*kl)[0].place_id, 1);
  EXPECT_NEAR((*kl)[0].cosine_distance, (*kl)[1].cosine_distance, 1e-6);
  auto cos = index.Search(qm, nullptr, {2, 2, Rerank::kCosine});
  ASSERT_TRUE(cos.ok());
  EXPECT_EQ(cos->size(), 2u);
  EXPECT_FALSE(index.Search(qm, nullptr, {2, 2, Rerank::kKl}).ok());
}

TEST(RouteIndex, RejectsBadPlacesAndQueries) {
  RouteIndex index(3);
  EXPECT_FALSE(index.Add({{1, 0}, {1, 1}, 0, {}, "", ""}).ok());               // short mean
  EXPECT_FALSE(index.Add({{1, 0, 0}, {1, -1, 1}, 0, {}, "", ""}).ok());        // negative variance
  EXPECT_FALSE(index.Add({{0, 0, 0}, {1, 1, 1}, 0, {}, "", ""}).ok());         // zero mean
  EXPECT_FALSE(index.Add({{NAN, 0, 1}, {1, 1, 1}, 0, {}, "", ""}).ok());       // NaN
  // Finite but impossible for a mean of unit vectors (family_bounds.h): these once
  // gave KL = inf or NaN at search time.
  EXPECT_FALSE(index.Add({{3e38f, 3e38f, 3e38f}, {1, 1, 1}, 0, {}, "", ""}).ok());
  EXPECT_FALSE(index.Add({{0.8f, 0.8f, 0.8f}, {1, 1, 1}, 0, {}, "", ""}).ok());  // norm 1.39
  EXPECT_FALSE(index.Add({{1, 0, 0}, {1, 3, 1}, 0, {}, "", ""}).ok());          // variance > 2
  EXPECT_FALSE(index.Add({{1e-4f, 0, 0}, {1, 1, 1}, 0, {}, "", ""}).ok());      // norm < 1e-3
  EXPECT_TRUE(index.Add({{0.6f, 0.8f, 0}, {2, 0, 1}, 0, {}, "", ""}).ok());     // at the bounds
  const float huge[] = {1e18f, 0, 0}, unit[] = {1, 1, 1};
  EXPECT_EQ(index.Search(huge, unit).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(index.Search(unit, unit).status().code(), absl::StatusCode::kInvalidArgument);
  // Within the bounds every distance is finite, even against a floored variance.
  const float far[] = {0, -1, 0}, wide[] = {2, 2, 2};
  auto extreme = index.Search(far, wide, {1, 1, Rerank::kKl});
  ASSERT_TRUE(extreme.ok()) << extreme.status();
  ASSERT_EQ(extreme->size(), 1u);
  EXPECT_TRUE(std::isfinite((*extreme)[0].kl));
  EXPECT_GT((*extreme)[0].kl, 1e5f);
  index = RouteIndex(3);
  // AddBatch is all-or-none.
  EXPECT_FALSE(index.AddBatch({{{1, 0, 0}, {1, 1, 1}, 0, {}, "", ""}, {{1, 0}, {1}, 0, {}, "", ""}}).ok());
  EXPECT_EQ(index.size(), 0u);
  const float q[] = {1, 0, 0}, v[] = {1, 1, 1};
  auto empty = index.Search(q, v);
  ASSERT_TRUE(empty.ok());
  EXPECT_TRUE(empty->empty());
  const float zero[] = {0, 0, 0};
  EXPECT_FALSE(index.Search(zero, v).ok());
  EXPECT_FALSE(index.Search(q, v, {0, 5}).ok());
  EXPECT_FALSE(index.GetPlace(0).ok());
}

TEST(RouteIndex, SerializeRoundTripAndCorruptionDetected) {
  std::mt19937 rng(3);
  RouteIndex index(8);
  for (int i = 0; i < 20; ++i) ASSERT_TRUE(index.Add(MakePlace(8, &rng, i)).ok());
  const std::string bytes = index.Serialize();
  auto back = RouteIndex::Deserialize(bytes);
  ASSERT_TRUE(back.ok()) << back.status();
  ASSERT_EQ(back->size(), 20u);
  for (int i = 0; i < 20; ++i) {
    auto a = index.GetPlace(i), b = back->GetPlace(i);
    ASSERT_TRUE(a.ok() && b.ok());
    EXPECT_EQ(a->timestamp_us, b->timestamp_us);
    EXPECT_EQ(a->run, b->run);
    EXPECT_DOUBLE_EQ(a->pose.yaw, b->pose.yaw);
    for (int k = 0; k < 8; ++k) {
      EXPECT_NEAR(a->mean[k], b->mean[k], 1e-6);
      EXPECT_EQ(a->variance[k], b->variance[k]);
    }
  }
  std::string flipped = bytes;
  flipped[bytes.size() / 2] ^= 0x40;
  EXPECT_FALSE(RouteIndex::Deserialize(flipped).ok());
  EXPECT_FALSE(RouteIndex::Deserialize(bytes.substr(0, bytes.size() - 9)).ok());
  EXPECT_FALSE(RouteIndex::Deserialize("not an index").ok());

  const std::string path = radarplace::testing_util::ScratchPath("route_index_test.idx");
  ASSERT_TRUE(index.Save(path).ok());
  auto loaded = RouteIndex::Load(path);
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  EXPECT_EQ(loaded->size(), 20u);
  EXPECT_FALSE(RouteIndex::Load(path + ".missing").ok());
}

TEST(RouteIndex, ScanContextsTravelWithTheirPlaces) {
  std::mt19937 rng(5);
  RouteIndex index(8);
  for (int i = 0; i < 4; ++i) {
    Place p = MakePlace(8, &rng, i);
    if (i != 2) p.scan_context = std::string(100 + i, static_cast<char>('a' + i));  // 2: none
    ASSERT_TRUE(index.Add(std::move(p)).ok());
  }
  Place huge = MakePlace(8, &rng, 9);
  huge.scan_context.assign(kMaxScanContextBytes + 1, 'x');
  const absl::Status refused = index.Add(huge);
  EXPECT_EQ(refused.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(refused.message().find("scan_context of 65537 bytes"), std::string::npos)
      << refused.message();
  EXPECT_EQ(index.size(), 4u);

  auto back = RouteIndex::Deserialize(index.Serialize());
  ASSERT_TRUE(back.ok()) << back.status();
  std::vector<std::string> got;
  ASSERT_TRUE(back->ScanContexts({3, 2, 0}, &got).ok());
  ASSERT_EQ(got.size(), 3u);
  EXPECT_EQ(got[0], std::string(103, 'd'));
  EXPECT_EQ(got[1], "");
  EXPECT_EQ(got[2], std::string(100, 'a'));
  EXPECT_EQ(back->GetPlace(1)->scan_context, std::string(101, 'b'));
  EXPECT_EQ(back->GetPlaceInfo(1)->scan_context, std::string(101, 'b'));
  EXPECT_EQ(back->ScanContexts({4}, &got).code(), absl::StatusCode::kOutOfRange);
}

// A version-2 image (before descriptors), written field by field as that version did:
// it still loads, its places without descriptors.
TEST(RouteIndex, VersionTwoImagesStillLoad) {
  std::mt19937 rng(6);
  std::vector<Place> places = {MakePlace(4, &rng, 1), MakePlace(4, &rng, 2)};
  ByteWriter w;
  PutOldImageStart(&w, 2, 4, places.size());
  w.Put(uint32_t{4});  // stored dim
  w.Put(uint8_t{0});   // float variances
  w.String("");        // no projection
  for (const Place& p : places) {
    PutOldPlaceInfo(&w, p);
    w.Put(1.0f);  // norm: MakePlace's means are unit vectors
    w.Floats(p.mean);
    w.Floats(p.variance);
  }
  w.Put(uint8_t{0});  // flat
  for (int k = 0; k < 5; ++k) w.Put(int32_t{0});
  w.String("");
  auto index = RouteIndex::Deserialize(w.Finish());
  ASSERT_TRUE(index.ok()) << index.status();
  ASSERT_EQ(index->size(), 2u);
  EXPECT_EQ(index->GetPlace(1)->run, places[1].run);
  EXPECT_EQ(index->GetPlace(1)->scan_context, "");
  auto found = index->Search(places[1].mean.data(), places[1].variance.data());
  ASSERT_TRUE(found.ok());
  EXPECT_EQ(found->front().place_id, 1);
}

TEST(RouteIndex, ConcurrentSearchesWhileAdding) {
  std::mt19937 rng(11);
  RouteIndex index(32);
  std::vector<Place> seed;
  for (int i = 0; i < 64; ++i) seed.push_back(MakePlace(32, &rng, i));
  ASSERT_TRUE(index.AddBatch(seed).ok());
  std::vector<Place> more;
  for (int i = 0; i < 64; ++i) more.push_back(MakePlace(32, &rng, 100 + i));
  std::atomic<int> failures{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      for (int i = 0; i < 50; ++i) {
        const Place& q = seed[(t * 13 + i) % seed.size()];
        auto r = index.Search(q.mean.data(), q.variance.data(), {1, 8});
        if (!r.ok() || r->empty() || (*r)[0].timestamp_us != q.timestamp_us) ++failures;
      }
    });
  }
  for (const Place& p : more) ASSERT_TRUE(index.Add(p).ok());
  for (auto& th : threads) th.join();
  EXPECT_EQ(failures.load(), 0);
  EXPECT_EQ(index.size(), 128u);
}

}  // namespace
}  // namespace radarplace::place
