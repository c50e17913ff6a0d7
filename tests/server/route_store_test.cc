#include "server/route_store.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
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

std::string ReadAll(const fs::path& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

void WriteAll(const fs::path& path, const std::string& text) {
  std::ofstream(path, std::ios::trunc) << text;
}

// A data dir with routes "r" (10 places) and "ok" (4 places), one version each.
std::string TwoRoutes(const std::string& prefix) {
  std::string dir = testing::MakeTempDir(prefix);
  auto store = RouteStore::Open(dir, {}, nullptr);
  EXPECT_TRUE(store.ok());
  EXPECT_TRUE((*store)->Commit(MakeRun("r", "a", 10, 1)).ok());
  EXPECT_TRUE((*store)->Commit(MakeRun("ok", "a", 4, 2)).ok());
  return dir;
}

// Opens `dir` and expects "ok" served and "r" unavailable with a reason holding
// `fragment`; returns the store.
std::unique_ptr<RouteStore> ExpectQuarantined(const std::string& dir, const std::string& fragment) {
  auto store = RouteStore::Open(dir, {}, nullptr);
  EXPECT_TRUE(store.ok()) << store.status();
  if (!store.ok()) return nullptr;
  EXPECT_NE((*store)->Get("ok"), nullptr);
  EXPECT_EQ((*store)->Get("r"), nullptr);
  auto unavailable = (*store)->Unavailable();
  EXPECT_EQ(unavailable.size(), 1u);
  if (!unavailable.empty()) {
    EXPECT_EQ(unavailable[0].first, "r");
    EXPECT_NE(unavailable[0].second.find(fragment), std::string::npos) << unavailable[0].second;
  }
  return std::move(*store);
}

TEST(RouteStoreTest, CorruptIndexQuarantinesOnlyThatRoute) {
  const std::string dir = TwoRoutes("corrupt");
  const fs::path index = fs::path(dir) / "routes/r/v00000001/index.bin";
  WriteAll(index, "garbage");
  auto store = ExpectQuarantined(dir, "index.bin");
  ASSERT_NE(store, nullptr);
  EXPECT_EQ(ReadAll(index), "garbage");  // left on disk untouched
  EXPECT_TRUE(fs::exists(fs::path(dir) / "routes/r/CURRENT"));
  // Appending to it is refused; replacing it repairs it.
  EXPECT_EQ(store->Commit(MakeRun("r", "b", 3, 5)).status().code(),
            absl::StatusCode::kFailedPrecondition);
  TeachRun replacement = MakeRun("r", "b", 3, 5);
  replacement.header.set_replace(true);
  auto replaced = store->Commit(std::move(replacement));
  ASSERT_TRUE(replaced.ok()) << replaced.status();
  EXPECT_EQ((*replaced)->info.num_places(), 3u);
  EXPECT_TRUE(store->Unavailable().empty());
  EXPECT_NE(store->Get("r"), nullptr);
}

TEST(RouteStoreTest, LostCurrentAdoptsTheCompleteVersion) {
  const std::string dir = TwoRoutes("lost-current");
  fs::remove(fs::path(dir) / "routes/r/CURRENT");
  auto store = RouteStore::Open(dir, {}, nullptr);
  ASSERT_TRUE(store.ok()) << store.status();
  ASSERT_NE((*store)->Get("r"), nullptr) << "a committed version is never deleted";
  EXPECT_EQ((*store)->Get("r")->info.num_places(), 10u);
  EXPECT_EQ(ReadAll(fs::path(dir) / "routes/r/CURRENT"), "v00000001\n");
  EXPECT_TRUE((*store)->Unavailable().empty());
}

TEST(RouteStoreTest, CurrentMustNameAVersionOfItsOwnRoute) {
  const std::string dir = TwoRoutes("current-escape");
  const fs::path current = fs::path(dir) / "routes/r/CURRENT";
  for (const std::string& text : {std::string("../ok/v00000001\n"), std::string("v00000007\n"),
                                  std::string("garbage"), std::string(5000, 'x')}) {
    SCOPED_TRACE(text.substr(0, 20));
    WriteAll(current, text);
    auto store = ExpectQuarantined(dir, "CURRENT");
    ASSERT_NE(store, nullptr);
    for (const auto& [id, reason] : store->Unavailable()) EXPECT_LT(reason.size(), 400u);
    // Neither route's data was touched: "ok" still serves all its places, and r's
    // own version folder is still there.
    EXPECT_EQ(store->Get("ok")->info.num_places(), 4u);
    EXPECT_TRUE(fs::exists(fs::path(dir) / "routes/r/v00000001/index.bin"));
    EXPECT_TRUE(fs::exists(fs::path(dir) / "routes/ok/v00000001/index.bin"));
  }
  WriteAll(current, "v00000001\n");  // repaired by hand: served again
  auto store = RouteStore::Open(dir, {}, nullptr);
  ASSERT_TRUE(store.ok());
  EXPECT_NE((*store)->Get("r"), nullptr);
}

TEST(RouteStoreTest, ManifestMustMatchItsFolderAndIndex) {
  const std::string dir = TwoRoutes("manifest");
  const fs::path manifest = fs::path(dir) / "routes/r/v00000001/manifest.json";
  const std::string original = ReadAll(manifest);
  ASSERT_NE(original.find("\"index_checksum\""), std::string::npos) << original;

  // Another route's version copied under this id.
  fs::remove_all(fs::path(dir) / "routes/r/v00000001");
  fs::copy(fs::path(dir) / "routes/ok/v00000001", fs::path(dir) / "routes/r/v00000001");
  ExpectQuarantined(dir, "does not match its folder");

  // A checksum that does not match the index file.
  fs::remove_all(fs::path(dir) / "routes/r/v00000001");
  const std::string dir2 = TwoRoutes("checksum");
  const fs::path manifest2 = fs::path(dir2) / "routes/r/v00000001/manifest.json";
  std::string text = ReadAll(manifest2);
  const size_t at = text.find("\"index_checksum\"");
  ASSERT_NE(at, std::string::npos);
  const size_t value = text.find('"', text.find(':', at)) + 1;
  text[value] = text[value] == '0' ? '1' : '0';
  WriteAll(manifest2, text);
  ExpectQuarantined(dir2, "checksum");
}

TEST(RouteStoreTest, DeleteRemovesAnUnavailableRoute) {
  const std::string dir = TwoRoutes("delete-quarantined");
  WriteAll(fs::path(dir) / "routes/r/CURRENT", "nonsense");
  auto store = ExpectQuarantined(dir, "CURRENT");
  ASSERT_NE(store, nullptr);
  auto deleted = store->Delete("r");
  ASSERT_TRUE(deleted.ok());
  EXPECT_TRUE(*deleted);
  EXPECT_TRUE(store->Unavailable().empty());
  EXPECT_FALSE(fs::exists(fs::path(dir) / "routes/r"));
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
    if (quantile == 0.5) {
      EXPECT_GT(by_cosine->max_kl, by_kl->max_kl);  // the orders differ
    }
    EXPECT_DOUBLE_EQ(by_cosine->max_uncertainty, by_kl->max_uncertainty);
  }
}


// With re-ranking, the value held out is the KL of the first re-ranked non-neighbour,
// the candidate acceptance would judge. Four places 20 s apart, unit means at 0°, 10°,
// 30° and 60°, variances 0.5 (so KL = |Δμ|² = 2 − 2 cos Δ). Places 0 and 2 share one
// Scan Context, 1 and 3 another whose columns are orthogonal to it (distance 1, so
// exp(8 · 1) demotes a place by ~3000×). Nearest others by KL: 0→1, 1→0, 2→1, 3→2; after
// re-ranking: 0→2, 1→3, 2→0, 3→1.
TEST(CalibrationTest, WithRerankingHoldsOutTheRerankedFirstPlace) {
  auto descriptor = [](int ring) {
    v1::ScanContextDescriptor d;
    d.set_rings(4);
    d.set_sectors(8);
    d.set_max_range_m(50);
    std::string cells(32, '\0');
    for (int s = 0; s < 8; ++s) cells[ring * 8 + s] = char(255);
    d.set_cells(cells);
    return d.SerializeAsString();
  };
  std::vector<place::Place> places(4);
  const double degrees[] = {0, 10, 30, 60};
  for (int i = 0; i < 4; ++i) {
    const double a = degrees[i] * M_PI / 180;
    places[i].mean = {static_cast<float>(std::cos(a)), static_cast<float>(std::sin(a))};
    places[i].variance = {0.5f, 0.5f};
    places[i].timestamp_us = int64_t{20'000'000} * i;
    places[i].scan_context = descriptor(i % 2 == 0 ? 0 : 3);
  }
  auto kl = [&](int a, int b) { return 2 - 2 * std::cos((degrees[a] - degrees[b]) * M_PI / 180); };
  CalibrationOptions options;
  options.kl_quantile = 0;  // the smallest held-out value
  auto plain = CalibrateFromRun(places, 2, options);
  options.scan_context = {10, 8};
  auto reranked = CalibrateFromRun(places, 2, options);
  ASSERT_TRUE(plain.ok() && reranked.ok()) << plain.status() << reranked.status();
  EXPECT_NEAR(plain->max_kl, kl(0, 1), 1e-4);
  EXPECT_NEAR(reranked->max_kl, std::min({kl(0, 2), kl(1, 3), kl(2, 0), kl(3, 1)}), 1e-4);
  options.kl_quantile = 1;  // the largest
  auto largest = CalibrateFromRun(places, 2, options);
  ASSERT_TRUE(largest.ok());
  EXPECT_NEAR(largest->max_kl, kl(1, 3), 1e-4);
  // Places without descriptors are held out as the plain order has them.
  for (auto& p : places) p.scan_context.clear();
  auto bare = CalibrateFromRun(places, 2, options);
  ASSERT_TRUE(bare.ok());
  options.scan_context = {};
  EXPECT_DOUBLE_EQ(bare->max_kl, CalibrateFromRun(places, 2, options)->max_kl);
}

}  // namespace
}  // namespace radarplace::server
