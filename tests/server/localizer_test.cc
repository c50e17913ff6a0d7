// LocalizeFamily's candidate order and acceptance under both rankings, on places built
// so that KL and cosine disagree.
#include "server/localizer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>

namespace radarplace::server {
namespace {

place::Place MakePlace(float x, float y, float variance, int64_t timestamp_us) {
  place::Place p;
  const float norm = std::sqrt(x * x + y * y);
  p.mean = {x / norm, y / norm, 0, 0};
  p.variance.assign(4, variance);
  p.timestamp_us = timestamp_us;
  p.run = "teach";
  return p;
}

// Place 0 points almost where the query does but is sure of itself (tiny variance), so
// the query's spread costs it a large KL; place 1 is further off by cosine but as
// spread as the query, so its KL is small.
RouteSnapshot TwoPlaceRoute() {
  auto index = std::make_shared<place::RouteIndex>(4);
  EXPECT_TRUE(index->Add(MakePlace(0.995f, 0.0998f, 1e-4f, 1'000'000)).ok());
  EXPECT_TRUE(index->Add(MakePlace(0.98f, 0.199f, 1e-2f, 2'000'000)).ok());
  RouteSnapshot route;
  route.info.set_route_id("loop");
  route.info.set_model_id("m1");
  route.info.set_dim(4);
  route.index = index;
  return route;
}

v1::Embedding Query() {
  v1::Embedding q;
  q.set_model_id("m1");
  for (float m : {1.0f, 0.0f, 0.0f, 0.0f}) q.add_mean(m);
  for (int k = 0; k < 4; ++k) q.add_variance(1e-2f);
  return q;
}

TEST(LocalizerTest, CandidatesFollowTheChosenOrder) {
  const RouteSnapshot route = TwoPlaceRoute();
  auto by_kl = LocalizeFamily(route, {Query()}, 2, 10, {}, place::Rerank::kKl);
  auto by_cosine = LocalizeFamily(route, {Query()}, 2, 10, {}, place::Rerank::kCosine);
  ASSERT_TRUE(by_kl.ok()) << by_kl.status();
  ASSERT_TRUE(by_cosine.ok()) << by_cosine.status();
  ASSERT_EQ(by_kl->candidates_size(), 2);
  ASSERT_EQ(by_cosine->candidates_size(), 2);
  EXPECT_EQ(by_kl->candidates(0).place_index(), 1u);
  EXPECT_LT(by_kl->candidates(0).kl_divergence(), by_kl->candidates(1).kl_divergence());
  EXPECT_EQ(by_cosine->candidates(0).place_index(), 0u);
  EXPECT_LT(by_cosine->candidates(0).cosine_distance(), by_cosine->candidates(1).cosine_distance());
  // Both distances are reported whatever the order, and agree between the two calls.
  EXPECT_FLOAT_EQ(by_kl->candidates(1).kl_divergence(), by_cosine->candidates(0).kl_divergence());
  EXPECT_FLOAT_EQ(by_kl->candidates(0).cosine_distance(),
                  by_cosine->candidates(1).cosine_distance());
}

TEST(LocalizerTest, AcceptanceJudgesTheFirstCandidateOfTheOrder) {
  const RouteSnapshot route = TwoPlaceRoute();
  auto probe = LocalizeFamily(route, {Query()}, 2, 10, {}, place::Rerank::kKl);
  ASSERT_TRUE(probe.ok());
  const double small_kl = probe->candidates(0).kl_divergence();
  const double large_kl = probe->candidates(1).kl_divergence();
  ASSERT_LT(small_kl * 2, large_kl);
  DefaultThresholds limits;
  limits.max_kl = (small_kl + large_kl) / 2;
  auto by_kl = LocalizeFamily(route, {Query()}, 1, 10, limits, place::Rerank::kKl);
  auto by_cosine = LocalizeFamily(route, {Query()}, 1, 10, limits, place::Rerank::kCosine);
  ASSERT_TRUE(by_kl.ok() && by_cosine.ok());
  EXPECT_TRUE(by_kl->accepted()) << by_kl->reason();
  EXPECT_FALSE(by_cosine->accepted());
  EXPECT_NE(by_cosine->reason().find("max_kl"), std::string::npos) << by_cosine->reason();
}

// Heading search: a second family (the query turned 180°) that lies on place 0 makes
// place 0 the best candidate, tagged with the turn; each place is listed once, at its
// nearest heading, and the uncertainty stays the as-driven family's.
TEST(LocalizerTest, HeadingSearchKeepsEachPlaceAtItsNearestHeading) {
  const RouteSnapshot route = TwoPlaceRoute();
  v1::Embedding as_driven;
  as_driven.set_model_id("m1");
  for (float m : {0.0f, 0.0f, 1.0f, 0.0f}) as_driven.add_mean(m);
  for (int k = 0; k < 4; ++k) as_driven.add_variance(2e-2f);
  v1::Embedding turned = Query();
  turned.set_quarter_turns(2);
  for (place::Rerank rank : {place::Rerank::kKl, place::Rerank::kCosine}) {
    auto alone = LocalizeFamily(route, {as_driven}, 2, 10, {}, rank);
    auto both = LocalizeFamily(route, {as_driven, turned}, 2, 10, {}, rank);
    ASSERT_TRUE(alone.ok() && both.ok());
    ASSERT_EQ(both->candidates_size(), 2);
    EXPECT_NE(both->candidates(0).place_index(), both->candidates(1).place_index());
    const uint64_t expected_best = rank == place::Rerank::kKl ? 1u : 0u;
    EXPECT_EQ(both->candidates(0).place_index(), expected_best);
    EXPECT_EQ(both->candidates(0).query_quarter_turns(), 2u);
    EXPECT_EQ(alone->candidates(0).query_quarter_turns(), 0u);
    EXPECT_LT(both->candidates(0).cosine_distance(), alone->candidates(0).cosine_distance());
    EXPECT_DOUBLE_EQ(both->query_uncertainty(), alone->query_uncertainty());
    EXPECT_NEAR(both->query_uncertainty(), 2e-2, 1e-7);
  }
}

}  // namespace
}  // namespace radarplace::server
