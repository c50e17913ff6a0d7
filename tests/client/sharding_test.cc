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
