#include "server/route_store.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>

#include "tests/server/test_support.h"

namespace fs = std::filesystem;

namespace radarplace::server {
namespace {

std::vector<place::Place> RandomPlaces(int n, int dim, uint32_t seed, const std::string& run) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> normal;
  std::vector<place::Place> places(n);
  for (int i = 0; i < n; ++i) {
    places[i].mean.resize(dim);
    places[i].variance.assign(dim, 0.01f);
    float norm = 0;
    for (float& v : places[i].mean) {
      v = normal(rng);
      norm += v * v;
    }
    for (float& v : places[i].mean) v /= std::sqrt(norm);
    places[i].timestamp_us = 1000 + i * 1'000'000;
    places[i].pose.x = i;
    places[i].run = run;
  }
  return places;
}

TeachRun MakeRun(const std::string& route, const std::string& name, int n, uint32_t seed) {
  TeachRun run;
  run.header.set_route_id(route);
  run.header.set_run_name(name);
  run.model_id = "m1";
  run.dim = 8;
  run.places = RandomPlaces(n, 8, seed, name);
  return run;
}

TEST(RouteStoreTest, CommitAppendReloadDelete) {
  std::string dir = testing::MakeTempDir("store");
  {
    auto store = RouteStore::Open(dir, {}, nullptr);
    ASSERT_TRUE(store.ok()) << store.status();
    auto v1 = (*store)->Commit(MakeRun("r", "a", 10, 1));
    ASSERT_TRUE(v1.ok()) << v1.status();
    EXPECT_EQ((*v1)->info.version(), 1u);
    auto v2 = (*store)->Commit(MakeRun("r", "b", 5, 2));
    ASSERT_TRUE(v2.ok()) << v2.status();
    EXPECT_EQ((*v2)->info.num_places(), 15u);
    EXPECT_EQ((*v1)->index->size(), 10u);  // a published snapshot never changes
    EXPECT_EQ((*store)->Get("r")->index->size(), 15u);
    TeachRun other_model = MakeRun("r", "c", 5, 3);
    other_model.model_id = "m2";
    EXPECT_EQ((*store)->Commit(other_model).status().code(), absl::StatusCode::kFailedPrecondition);
    EXPECT_EQ((*store)->Commit(MakeRun("r", "a", 5, 3)).status().code(), absl::StatusCode::kAlreadyExists);
    ASSERT_TRUE((*store)->Commit(MakeRun("gone", "a", 3, 4)).ok());
    EXPECT_EQ((*store)->num_routes(), 2);
    EXPECT_EQ((*store)->num_places(), 18);
    auto deleted = (*store)->Delete("gone");
    ASSERT_TRUE(deleted.ok());
    EXPECT_TRUE(*deleted);
    EXPECT_FALSE(*(*store)->Delete("gone"));
  }
  // Only the live version is on disk.
  EXPECT_TRUE(fs::exists(fs::path(dir) / "routes/r/CURRENT"));
  EXPECT_TRUE(fs::exists(fs::path(dir) / "routes/r/v00000002/index.bin"));
  EXPECT_FALSE(fs::exists(fs::path(dir) / "routes/r/v00000001"));
  EXPECT_FALSE(fs::exists(fs::path(dir) / "routes/gone"));

  // Leftovers of interrupted writes are cleaned at the next open.
  fs::create_directories(fs::path(dir) / "routes/r/.tmp-v00000003");
  fs::create_directories(fs::path(dir) / "routes/half");  // first upload never committed
  fs::create_directories(fs::path(dir) / "routes/.deleted-x-1");
  auto store = RouteStore::Open(dir, {}, nullptr);
  ASSERT_TRUE(store.ok()) << store.status();
  ASSERT_NE((*store)->Get("r"), nullptr);
  EXPECT_EQ((*store)->Get("r")->info.version(), 2u);
  EXPECT_EQ((*store)->Get("r")->info.runs_size(), 2);
  EXPECT_EQ((*store)->Get("half"), nullptr);
  EXPECT_FALSE(fs::exists(fs::path(dir) / "routes/r/.tmp-v00000003"));
  EXPECT_FALSE(fs::exists(fs::path(dir) / "routes/half"));
  EXPECT_FALSE(fs::exists(fs::path(dir) / "routes/.deleted-x-1"));
  auto place = (*store)->Get("r")->index->GetPlace(12);
  ASSERT_TRUE(place.ok());
  EXPECT_EQ(place->run, "b");
  EXPECT_DOUBLE_EQ(place->pose.x, 2.0);
}

TEST(RouteStoreTest, CorruptIndexIsReportedNotServed) {
  std::string dir = testing::MakeTempDir("corrupt");
  {
    auto store = RouteStore::Open(dir, {}, nullptr);
    ASSERT_TRUE(store.ok());
    ASSERT_TRUE((*store)->Commit(MakeRun("r", "a", 10, 1)).ok());
  }
  std::ofstream(fs::path(dir) / "routes/r/v00000001/index.bin", std::ios::trunc) << "garbage";
  auto store = RouteStore::Open(dir, {}, nullptr);
  ASSERT_FALSE(store.ok());
  EXPECT_EQ(store.status().code(), absl::StatusCode::kDataLoss);
  EXPECT_NE(store.status().message().find("route r"), std::string::npos) << store.status();
}

TEST(RouteStoreTest, NamesAreValidated) {
  EXPECT_TRUE(ValidateName("route-1.a_b", "f").ok());
  EXPECT_FALSE(ValidateName("", "f").ok());
  EXPECT_FALSE(ValidateName(".hidden", "f").ok());
  EXPECT_FALSE(ValidateName("a/b", "f").ok());
  EXPECT_FALSE(ValidateName(std::string(129, 'a'), "f").ok());
}

TEST(CalibrationTest, ThresholdsComeFromNonNeighbourPlaces) {
  auto places = RandomPlaces(50, 8, 7, "a");
  CalibrationOptions options;
  options.exclusion_us = 2'500'000;
  auto calibration = CalibrateFromRun(places, 8, options);
  ASSERT_TRUE(calibration.ok()) << calibration.status();
  EXPECT_EQ(calibration->held_out, 50);
  EXPECT_GT(calibration->max_kl, 0.0);
  EXPECT_NEAR(calibration->max_uncertainty, 0.01 * 1.5, 1e-6);
  // With every place inside one exclusion window, nothing can be compared.
  options.exclusion_us = 100'000'000;
  EXPECT_EQ(CalibrateFromRun(places, 8, options).status().code(), absl::StatusCode::kFailedPrecondition);
}

// Calibration takes the nearest other place in the order localization uses. KL order
// puts the smallest KL first, so every held-out place's value, and so the quantile, is
// at least as large under cosine order.
TEST(CalibrationTest, FollowsTheLocalizationOrder) {
  auto places = RandomPlaces(80, 8, 11, "a");
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> spread(0.0005f, 0.1f);
  for (auto& p : places) {
    for (float& v : p.variance) v = spread(rng);
  }
  for (double quantile : {0.05, 0.5}) {
    CalibrationOptions options;
    options.exclusion_us = 2'500'000;
    options.kl_quantile = quantile;
    auto by_kl = CalibrateFromRun(places, 8, options);
    options.rank_by = place::Rerank::kCosine;
    auto by_cosine = CalibrateFromRun(places, 8, options);
    ASSERT_TRUE(by_kl.ok() && by_cosine.ok());
    EXPECT_GE(by_cosine->max_kl, by_kl->max_kl) << quantile;
    if (quantile == 0.5) EXPECT_GT(by_cosine->max_kl, by_kl->max_kl);  // the orders differ
    EXPECT_DOUBLE_EQ(by_cosine->max_uncertainty, by_kl->max_uncertainty);
  }
}

}  // namespace
}  // namespace radarplace::server
