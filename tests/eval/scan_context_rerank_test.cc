#include "lib/eval/scan_context_rerank.h"

#include <cmath>
#include <random>

#include "gtest/gtest.h"
#include "lib/radar/azimuth_roll.h"

namespace radarplace::eval {
namespace {

using baseline::ScanContext;

// A scan of a few bright walls at random ranges and bearings: enough structure that two
// seeds give clearly different descriptors.
ScanContext Walls(uint32_t seed, int roll_azimuths = 0) {
  radar::PolarScan scan = radar::MakeEmptyScan(240, 200, 0.5);
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> az(0, 239), bin(20, 190), width(3, 20);
  for (int wall = 0; wall < 10; ++wall) {
    const int a0 = az(rng), b = bin(rng), w = width(rng);
    for (int a = a0; a < a0 + w; ++a) {
      for (int k = 0; k < 6; ++k) scan.row(a % 240)[b + k] = 220;
    }
  }
  if (roll_azimuths != 0) scan = radar::RollAzimuths(scan, roll_azimuths);
  auto sc = baseline::MakeScanContext(scan);
  EXPECT_TRUE(sc.ok()) << sc.status();
  return *sc;
}

TEST(ScanContextRerankTest, WeightZeroChangesNothing) {
  const std::vector<ScanContext> queries = {Walls(1)};
  const std::vector<ScanContext> map = {Walls(2), Walls(1, 30), Walls(3)};
  std::vector<float> d = {1.0f, 1.2f, 5.0f};
  const std::vector<float> before = d;
  ScanContextRerankOptions o;
  o.candidates = 2;
  o.weight = 0;
  ASSERT_TRUE(RerankWithScanContext(queries, map, o, &d).ok());
  EXPECT_EQ(d, before);
}

TEST(ScanContextRerankTest, TheSameSceneTurnedOvertakesALookAlikeInTheShortlist) {
  const std::vector<ScanContext> queries = {Walls(1)};
  // Map scan 1 is the query's scene seen at another heading; scan 0 is another scene
  // that the method found slightly nearer.
  const std::vector<ScanContext> map = {Walls(2), Walls(1, 30), Walls(3)};
  std::vector<float> d = {1.0f, 1.2f, 5.0f};
  ScanContextRerankOptions o;
  o.candidates = 2;
  o.weight = 16;
  ASSERT_TRUE(RerankWithScanContext(queries, map, o, &d).ok());
  const float sc0 = baseline::ScanContextDistance(queries[0], map[0]).distance;
  const float sc1 = baseline::ScanContextDistance(queries[0], map[1]).distance;
  ASSERT_LT(sc1, 0.05f);
  ASSERT_GT(sc0, sc1 + 0.05f);
  EXPECT_FLOAT_EQ(d[0], 1.0f * std::exp(16.0f * sc0));
  EXPECT_FLOAT_EQ(d[1], 1.2f * std::exp(16.0f * sc1));
  EXPECT_LT(d[1], d[0]);
  // Outside the shortlist: scaled as if its Scan Context distance were the largest, 2.
  EXPECT_FLOAT_EQ(d[2], 5.0f * std::exp(32.0f));
}

TEST(ScanContextRerankTest, NoPlaceOutsideTheShortlistOvertakesOneInIt) {
  const std::vector<ScanContext> queries = {Walls(1)};
  const std::vector<ScanContext> map = {Walls(2), Walls(1, 30)};
  std::vector<float> d = {1.0f, 1.2f};  // the true scene is second: outside a 1-place list
  ScanContextRerankOptions o;
  o.candidates = 1;
  o.weight = 16;
  ASSERT_TRUE(RerankWithScanContext(queries, map, o, &d).ok());
  EXPECT_LT(d[0], d[1]);
}

TEST(ScanContextRerankTest, EachQueryRowIsItsOwnShortlist) {
  const std::vector<ScanContext> queries = {Walls(1), Walls(2, 60)};
  const std::vector<ScanContext> map = {Walls(2), Walls(1, 30)};
  // Row 0 prefers the look-alike, row 1 already prefers its own scene (map 0).
  std::vector<float> d = {1.0f, 1.1f, 1.0f, 1.1f};
  ScanContextRerankOptions o;
  o.candidates = 2;
  o.weight = 16;
  ASSERT_TRUE(RerankWithScanContext(queries, map, o, &d).ok());
  EXPECT_LT(d[1], d[0]);
  EXPECT_LT(d[2], d[3]);
}

TEST(ScanContextRerankTest, BadArgumentsAreRefusedAndNameWhatIsWrong) {
  const std::vector<ScanContext> queries = {Walls(1)};
  const std::vector<ScanContext> map = {Walls(2), Walls(3)};
  std::vector<float> d = {1.0f, 2.0f, 3.0f};
  auto s = RerankWithScanContext(queries, map, {}, &d);
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("3 entries, expected 1 queries × 2 map scans"), std::string::npos)
      << s.message();
  d = {1.0f, 2.0f};
  ScanContextRerankOptions o;
  o.candidates = 0;
  EXPECT_NE(RerankWithScanContext(queries, map, o, &d).message().find("candidates"),
            std::string::npos);
  o.candidates = 2;
  o.weight = -1;
  EXPECT_NE(RerankWithScanContext(queries, map, o, &d).message().find("weight"),
            std::string::npos);
  o.weight = NAN;
  EXPECT_FALSE(RerankWithScanContext(queries, map, o, &d).ok());
  EXPECT_EQ(d, (std::vector<float>{1.0f, 2.0f}));  // refused calls leave the matrix alone
}

}  // namespace
}  // namespace radarplace::eval
