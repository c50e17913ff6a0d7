// The route store's index policy: a route crosses from flat to approximate search as it
// grows, keeps its structure and compact families across a restart (whatever the
// restarted server's policy) with identical answers, and a compact server refuses a
// run of a model its projection was not fit for.
#include "server/route_index_policy.h"

#include <gtest/gtest.h>


#include "server/route_store.h"
#include "tests/server/test_support.h"

namespace radarplace::server {
namespace {

constexpr int kDim = 16;


std::vector<int64_t> Answers(const RouteSnapshot& route, const TeachRun& probe) {
  std::vector<int64_t> ids;
  for (size_t i = 0; i < probe.places.size(); i += 7) {
    auto r = route.index->Search(probe.places[i].mean.data(), probe.places[i].variance.data(),
                                 {3, 20});
    EXPECT_TRUE(r.ok()) << r.status();
    for (const auto& c : *r) ids.push_back(c.place_id);
  }
  return ids;
}

TEST(RouteIndexPolicy, ChoosesBySizeUnlessForced) {
  RouteIndexPolicy policy;
  policy.approximate_above = 100;
  EXPECT_EQ(ChooseSearch(policy, 99).kind, place::SearchKind::kFlat);
  EXPECT_EQ(ChooseSearch(policy, 100).kind, place::SearchKind::kHnsw);
  policy.forced = place::SearchKind::kIvf;
  EXPECT_EQ(ChooseSearch(policy, 5).kind, place::SearchKind::kIvf);
}

TEST(RouteIndexPolicy, RouteTurnsApproximateAndKeepsItAcrossRestart) {
  const std::string dir = testing::MakeTempDir("policy");
  RouteStoreOptions grow;
  grow.index.approximate_above = 300;
  const TeachRun first = testing::RandomTeachRun("a", 200, 1, kDim);
  const TeachRun second = testing::RandomTeachRun("b", 200, 2, kDim);
  std::vector<int64_t> before;
  {
    auto store = RouteStore::Open(dir, grow, nullptr);
    ASSERT_TRUE(store.ok()) << store.status();
    auto v1 = (*store)->Commit(first);
    ASSERT_TRUE(v1.ok()) << v1.status();
    EXPECT_EQ((*v1)->info.search_structure(), "flat");
    EXPECT_EQ((*v1)->info.stored_dim(), static_cast<uint32_t>(kDim));
    EXPECT_GT((*v1)->info.memory_bytes(), 200u * kDim * 8);
    auto v2 = (*store)->Commit(second);
    ASSERT_TRUE(v2.ok()) << v2.status();
    EXPECT_EQ((*v2)->info.search_structure(), "hnsw");
    EXPECT_EQ((*v2)->index->size(), 400u);
    before = Answers(**v2, second);
    // The revisited places are found first.
    auto r = (*v2)->index->Search(second.places[50].mean.data(), second.places[50].variance.data());
    ASSERT_TRUE(r.ok());
    EXPECT_EQ((*r)[0].place_id, 250);
  }
  // A server restarted with another policy serves the route as it was committed.
  RouteStoreOptions flat;
  flat.index.forced = place::SearchKind::kFlat;
  auto store = RouteStore::Open(dir, flat, nullptr);
  ASSERT_TRUE(store.ok()) << store.status();
  auto route = (*store)->Get("r");
  ASSERT_NE(route, nullptr);
  EXPECT_EQ(route->info.search_structure(), "hnsw");
  EXPECT_EQ(route->index->search_options().kind, place::SearchKind::kHnsw);
  EXPECT_EQ(Answers(*route, second), before);
}

TEST(RouteIndexPolicy, CompactRoutesPersistAndRefuseOtherModels) {
  const std::string dir = testing::MakeTempDir("compact");
  const TeachRun teach = testing::RandomTeachRun("a", 300, 3, kDim);
  std::vector<float> means;
  for (const auto& p : teach.places) means.insert(means.end(), p.mean.begin(), p.mean.end());
  auto projection = place::FamilyProjection::Fit("m1", kDim, means.data(), 300, {8, false});
  ASSERT_TRUE(projection.ok());
  RouteStoreOptions compact;
  compact.index.projection = std::make_shared<const place::FamilyProjection>(*projection);
  std::vector<int64_t> before;
  {
    auto store = RouteStore::Open(dir, compact, nullptr);
    ASSERT_TRUE(store.ok());
    auto v1 = (*store)->Commit(teach);
    ASSERT_TRUE(v1.ok()) << v1.status();
    EXPECT_EQ((*v1)->info.stored_dim(), 8u);
    EXPECT_TRUE((*v1)->index->compact());
    before = Answers(**v1, teach);
    TeachRun other = testing::RandomTeachRun("x", 10, 4, kDim, "m2");
    other.header.set_route_id("other");
    auto refused = (*store)->Commit(other);
    EXPECT_EQ(refused.status().code(), absl::StatusCode::kFailedPrecondition);
    EXPECT_NE(refused.status().message().find("m1"), std::string::npos) << refused.status();
  }
  auto store = RouteStore::Open(dir, {}, nullptr);  // no projection configured now
  ASSERT_TRUE(store.ok()) << store.status();
  auto route = (*store)->Get("r");
  ASSERT_NE(route, nullptr);
  EXPECT_TRUE(route->index->compact());
  EXPECT_EQ(route->info.stored_dim(), 8u);
  EXPECT_EQ(Answers(*route, teach), before);
  // Appending keeps the route compact even though this server would store exact.
  auto v2 = (*store)->Commit(testing::RandomTeachRun("b", 20, 5, kDim));
  ASSERT_TRUE(v2.ok()) << v2.status();
  EXPECT_TRUE((*v2)->index->compact());
}

}  // namespace
}  // namespace radarplace::server
