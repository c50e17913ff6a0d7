#include "client/shard_map.h"

#include <gtest/gtest.h>

#include <map>

#include "absl/strings/str_cat.h"

namespace radarplace::client {
namespace {

std::vector<std::string> Shards(int n) {
  std::vector<std::string> out;
  for (int i = 0; i < n; ++i) out.push_back(absl::StrCat("map-", i, ".map:50051"));
  return out;
}

TEST(StableHashTest, IsFixedAcrossBuilds) {
  // Clients of different releases must agree on owners: pin the function's values.
  EXPECT_EQ(StableHash64(""), StableHash64(""));
  EXPECT_NE(StableHash64("a"), StableHash64("b"));
  const uint64_t a = StableHash64("route-1");
  EXPECT_EQ(a, StableHash64(std::string("route-") + "1"));
  // FNV-1a of "" is the offset basis; the finaliser maps it to this constant.
  uint64_t h = 14695981039346656037ull;
  h ^= h >> 30; h *= 0xbf58476d1ce4e5b9ull; h ^= h >> 27; h *= 0x94d049bb133111ebull; h ^= h >> 31;
  EXPECT_EQ(StableHash64(""), h);
}

TEST(ShardMapTest, SpreadsRoutesEvenlyAndDeterministically) {
  auto map = ShardMap::Create(Shards(3));
  ASSERT_TRUE(map.ok());
  std::map<size_t, int> counts;
  for (int r = 0; r < 3000; ++r) ++counts[map->OwnerIndex(absl::StrCat("route-", r))];
  ASSERT_EQ(counts.size(), 3u);
  for (const auto& [shard, count] : counts) {
    EXPECT_GT(count, 850) << "shard " << shard;
    EXPECT_LT(count, 1150) << "shard " << shard;
  }
  auto again = ShardMap::Create(Shards(3));
  for (int r = 0; r < 100; ++r) {
    EXPECT_EQ(map->Owner(absl::StrCat("route-", r)), again->Owner(absl::StrCat("route-", r)));
  }
}

TEST(ShardMapTest, AddingAShardMovesOnlyRoutesToIt) {
  auto three = ShardMap::Create(Shards(3));
  auto four = ShardMap::Create(Shards(4));
  int moved = 0;
  for (int r = 0; r < 4000; ++r) {
    const std::string route = absl::StrCat("route-", r);
    if (three->Owner(route) != four->Owner(route)) {
      ++moved;
      EXPECT_EQ(four->Owner(route), "map-3.map:50051");  // never between old shards
    }
  }
  EXPECT_GT(moved, 800);   // about a quarter
  EXPECT_LT(moved, 1200);
}

TEST(ShardMapTest, PlacementPinsRoutes) {
  auto map = ShardMap::CreateWithPlacementText(
      Shards(3), "# pins\ncity  map-2.map:50051\n\nharbour map-0.map:50051  # comment\n", "p.txt");
  ASSERT_TRUE(map.ok()) << map.status();
  EXPECT_EQ(map->Owner("city"), "map-2.map:50051");
  EXPECT_EQ(map->Owner("harbour"), "map-0.map:50051");
  EXPECT_TRUE(map->IsPinned("city"));
  EXPECT_FALSE(map->IsPinned("other"));
}

TEST(ShardMapTest, RejectsBadInput) {
  EXPECT_FALSE(ShardMap::Create({}).ok());
  EXPECT_FALSE(ShardMap::Create({"a:1", "a:1"}).ok());
  auto unknown = ShardMap::CreateWithPlacementText(Shards(2), "city map-9.map:50051\n", "p.txt");
  ASSERT_FALSE(unknown.ok());
  EXPECT_NE(unknown.status().message().find("p.txt:1"), std::string::npos);
  EXPECT_NE(unknown.status().message().find("map-9"), std::string::npos);
  auto twice = ShardMap::CreateWithPlacementText(
      Shards(2), "city map-0.map:50051\ncity map-1.map:50051\n", "p.txt");
  ASSERT_FALSE(twice.ok());
  EXPECT_NE(twice.status().message().find("p.txt:2"), std::string::npos);
  auto fields = ShardMap::CreateWithPlacementText(Shards(2), "city\n", "p.txt");
  EXPECT_FALSE(fields.ok());
  EXPECT_FALSE(ShardMap::CreateWithPlacement(Shards(2), "/nonexistent/placement").ok());
}

}  // namespace
}  // namespace radarplace::client

namespace radarplace::client {
namespace {

TEST(ShardMapTest, ReplicasAreTheTopWeightsWithTheSamePrimary) {
  auto one = ShardMap::Create(Shards(5));
  auto two = ShardMap::Create(Shards(5), 2);
  ASSERT_TRUE(two.ok());
  std::map<size_t, int> load;
  for (int r = 0; r < 1000; ++r) {
    const std::string route = absl::StrCat("route-", r);
    const std::vector<size_t> owners = two->OwnerIndices(route);
    ASSERT_EQ(owners.size(), 2u);
    EXPECT_NE(owners[0], owners[1]);
    EXPECT_EQ(owners[0], one->OwnerIndex(route));  // adding replicas keeps the primary
    for (size_t o : owners) ++load[o];
  }
  for (const auto& [shard, count] : load) EXPECT_GT(count, 300) << shard;  // 400 each on average
  EXPECT_FALSE(ShardMap::Create(Shards(2), 3).ok());
  EXPECT_FALSE(ShardMap::Create(Shards(2), 0).ok());
}

TEST(ShardMapTest, PlacementListsReplicas) {
  auto map = ShardMap::CreateWithPlacementText(
      Shards(3), "city map-2.map:50051 map-0.map:50051\n", "p.txt", 2);
  ASSERT_TRUE(map.ok()) << map.status();
  EXPECT_EQ(map->OwnerIndices("city"), (std::vector<size_t>{2, 0}));
  auto twice = ShardMap::CreateWithPlacementText(
      Shards(3), "city map-2.map:50051 map-2.map:50051\n", "p.txt");
  ASSERT_FALSE(twice.ok());
  EXPECT_NE(twice.status().message().find("listed twice"), std::string::npos);
}

}  // namespace
}  // namespace radarplace::client
