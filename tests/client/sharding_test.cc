// Three map shards and one embedding server on loopback: uploads spread over the
// shards by route id, each call reaches the owning shard, and a stopped shard makes
// only its own routes UNAVAILABLE.
#include <gtest/gtest.h>

#include <map>
#include <set>

#include "client/foray_places.h"
#include "client/shard_map.h"
#include "lib/radar/foray.h"
#include "tests/client/server_fixture.h"

namespace radarplace::client {
namespace {

using namespace testing;  // NOLINT: the fixture helpers

TEST(ShardingTest, RoutesLiveOnTheirShardAndFailIndependently) {
  ServerSpec embed_spec;
  embed_spec.map = false;
  auto embedding = StartTestServer(embed_spec);
  std::vector<std::unique_ptr<server::Server>> shards;
  std::vector<std::string> targets;
  for (int i = 0; i < 3; ++i) {
    ServerSpec spec;
    spec.embedding = false;
    spec.embedding_target = embedding->target();
    shards.push_back(StartTestServer(spec));
    targets.push_back(shards.back()->target());
  }
  ClientOptions options;
  options.map_targets = targets;
  options.embedding_target = embedding->target();
  options.connection.token = kOperatorToken;
  options.connection.retry.max_attempts = 2;
  options.connection.retry.initial_backoff_s = 0.05;
  auto client = RadarplaceClient::Create(options);
  ASSERT_TRUE(client.ok()) << client.status();

  // Route names until every shard owns at least two.
  std::vector<std::string> routes;
  std::map<size_t, int> per_shard;
  for (int r = 0; routes.size() < 12 || per_shard.size() < 3; ++r) {
    routes.push_back("route-" + std::to_string(r));
    ++per_shard[(*client)->shards().OwnerIndex(routes.back())];
    ASSERT_LT(r, 100);
  }
  auto info = (*client)->GetModelInfo();
  ASSERT_TRUE(info.ok()) << info.status();
  ScanPreparer preparer(Preparation::kCartesian, *info);
  for (const auto& route : routes) {
    auto source = ForayPlaceSource::Open(World().teach, preparer, /*every=*/5);
    ASSERT_TRUE(source.ok());
    v1::TeachRunHeader header;
    header.set_route_id(route);
    header.set_run_name("teach");
    auto uploaded = (*client)->UploadTeachRun(header, **source);
    ASSERT_TRUE(uploaded.ok()) << route << ": " << uploaded.status();
  }
  // Each shard holds exactly the routes the shard map gives it.
  for (size_t s = 0; s < 3; ++s) {
    auto only = ClientFor({targets[s]}, kOperatorToken);
    std::set<std::string> held;
    for (const auto& r : only->ListRoutes().routes) held.insert(r.route.route_id());
    std::set<std::string> expected;
    for (const auto& route : routes) {
      if ((*client)->shards().OwnerIndex(route) == s) expected.insert(route);
    }
    EXPECT_EQ(held, expected) << "shard " << s;
    EXPECT_GE(held.size(), 1u);
  }
  RouteListing all = (*client)->ListRoutes();
  EXPECT_EQ(all.routes.size(), routes.size());
  EXPECT_TRUE(all.failures.empty());

  auto query = radar::Foray::Open(World().query);
  ASSERT_TRUE(query.ok());
  v1::LocalizeRequest request;
  *request.mutable_scan() = *preparer.Prepare(*query->ReadScan(3));
  for (const auto& route : routes) {
    request.set_route_id(route);
    auto response = (*client)->LocalizeScan(request);
    ASSERT_TRUE(response.ok()) << route << ": " << response.status();
    EXPECT_EQ(response->route_id(), route);
  }

  // Stop one shard: its routes fail UNAVAILABLE, every other route still answers.
  const size_t stopped = 1;
  shards[stopped]->Shutdown(absl::Milliseconds(100));
  for (const auto& route : routes) {
    request.set_route_id(route);
    auto response = (*client)->LocalizeScan(request);
    if ((*client)->shards().OwnerIndex(route) == stopped) {
      EXPECT_EQ(response.status().code(), absl::StatusCode::kUnavailable) << route;
      EXPECT_NE(response.status().message().find(targets[stopped]), std::string::npos);
    } else {
      EXPECT_TRUE(response.ok()) << route << ": " << response.status();
    }
  }
  RouteListing partial = (*client)->ListRoutes();
  ASSERT_EQ(partial.failures.size(), 1u);
  EXPECT_EQ(partial.routes.size(), routes.size() - per_shard[stopped]);
}

}  // namespace
}  // namespace radarplace::client

namespace radarplace::client {
namespace {

using namespace testing;  // NOLINT: the fixture helpers

TEST(ShardingTest, ReplicatedRoutesSurviveAStoppedShardAndMovesAreFlagged) {
  ServerSpec embed_spec;
  embed_spec.map = false;
  auto embedding = StartTestServer(embed_spec);
  std::vector<std::unique_ptr<server::Server>> shards;
  std::vector<std::string> targets;
  for (int i = 0; i < 4; ++i) {
    ServerSpec spec;
    spec.embedding = false;
    spec.embedding_target = embedding->target();
    shards.push_back(StartTestServer(spec));
    targets.push_back(shards.back()->target());
  }
  auto make = [&](std::vector<std::string> shard_list, int replication) {
    ClientOptions options;
    options.map_targets = std::move(shard_list);
    options.embedding_target = embedding->target();
    options.replication = replication;
    options.connection.token = kOperatorToken;
    options.connection.retry.max_attempts = 2;
    options.connection.retry.initial_backoff_s = 0.05;
    auto client = RadarplaceClient::Create(options);
    EXPECT_TRUE(client.ok()) << client.status();
    return std::move(*client);
  };
  // Three shards, two replicas per route; the fourth server joins later.
  auto client = make({targets[0], targets[1], targets[2]}, 2);
  auto info = client->GetModelInfo();
  ASSERT_TRUE(info.ok());
  ScanPreparer preparer(Preparation::kCartesian, *info);
  std::vector<std::string> routes;
  for (int r = 0; r < 6; ++r) routes.push_back("replicated-" + std::to_string(r));
  for (const auto& route : routes) {
    auto source = ForayPlaceSource::Open(World().teach, preparer, /*every=*/8);
    ASSERT_TRUE(source.ok());
    v1::TeachRunHeader header;
    header.set_route_id(route);
    header.set_run_name("teach");
    ASSERT_TRUE(client->UploadTeachRun(header, **source).ok()) << route;
  }
  RouteListing listing = client->ListRoutes();
  ASSERT_EQ(listing.routes.size(), routes.size());
  for (const auto& r : listing.routes) {
    EXPECT_EQ(r.shards.size(), 2u) << r.route.route_id();
    EXPECT_FALSE(r.misplaced) << r.route.route_id();
  }

  // Any one shard down: every route still answers from its other replica.
  shards[0]->Shutdown(absl::Milliseconds(100));
  auto query = radar::Foray::Open(World().query);
  v1::LocalizeRequest request;
  *request.mutable_scan() = *preparer.Prepare(*query->ReadScan(2));
  for (const auto& route : routes) {
    request.set_route_id(route);
    for (int k = 0; k < 2; ++k) {  // both round-robin starting points
      auto response = client->LocalizeScan(request);
      EXPECT_TRUE(response.ok()) << route << ": " << response.status();
    }
    EXPECT_TRUE(client->GetRoute(route).ok()) << route;
  }

  // A client that lists a fourth shard computes other owners for some routes: the
  // listing flags exactly those (their data has not moved).
  auto grown = make({targets[1], targets[2], targets[3]}, 2);
  RouteListing after = grown->ListRoutes();
  EXPECT_TRUE(after.failures.empty());
  ASSERT_EQ(after.routes.size(), routes.size());
  int misplaced = 0;
  for (const auto& r : after.routes) {
    misplaced += r.misplaced;
    std::set<std::string> now(r.shards.begin(), r.shards.end());
    std::set<std::string> owners;
    for (size_t i : grown->shards().OwnerIndices(r.route.route_id())) {
      owners.insert(grown->shards().shards()[i]);
    }
    EXPECT_EQ(r.misplaced, now != owners) << r.route.route_id();
  }
  // Shard 0 held two thirds of the routes; it is gone from the new list.
  EXPECT_GE(misplaced, 1);
}

}  // namespace
}  // namespace radarplace::client
