#include "lib/radar/scan_cache.h"

#include <sys/stat.h>

#include <atomic>
#include <fstream>
#include <random>
#include <thread>

#include <gtest/gtest.h>

#include "lib/radar/oxford_png.h"
#include "tests/radar/radar_test_util.h"

namespace radarplace::radar {
namespace {

// An Oxford foray of `n` random 16 × 300 scans.
std::shared_ptr<const Foray> MakeForay(int n, std::vector<PolarScan>* written) {
  const std::string dir = testing_util::MakeTempDir();
  ::mkdir((dir + "/radar").c_str(), 0755);
  std::ofstream index(dir + "/radar.timestamps");
  std::mt19937 rng(1);
  for (int k = 0; k < n; ++k) {
    const int64_t ts = 5000000 + k * 250000;
    index << ts << " 1\n";
    PolarScan scan = MakeEmptyScan(16, 300, kOxfordRangeResolutionM, ts);
    for (auto& p : scan.power) p = static_cast<uint8_t>(rng());
    EXPECT_TRUE(WriteOxfordScan(dir + "/radar/" + std::to_string(ts) + ".png", scan).ok());
    written->push_back(scan);
  }
  index.close();
  absl::StatusOr<Foray> foray = Foray::Open(dir);
  EXPECT_TRUE(foray.ok()) << foray.status();
  return std::make_shared<const Foray>(std::move(*foray));
}

TEST(ScanCacheTest, CropsToTheBinsTheGeometryNeeds) {
  std::vector<PolarScan> written;
  auto foray = MakeForay(2, &written);
  const CartesianGeometry g{16, 0.5};  // corner at ~5.3 m → ~125 bins of 4.32 cm
  CroppedScanCache cache(foray, g, 1 << 20);
  const int needed = g.BinsNeeded(kOxfordRangeResolutionM);
  ASSERT_LT(needed, 300);
  EXPECT_EQ(cache.bins_kept(), needed);
  absl::StatusOr<std::shared_ptr<const PolarScan>> scan = cache.Get(1);
  ASSERT_TRUE(scan.ok()) << scan.status();
  EXPECT_EQ((*scan)->num_bins, needed);
  EXPECT_EQ((*scan)->timestamp_us, written[1].timestamp_us);
  for (int a = 0; a < 16; ++a)
    for (int b = 0; b < needed; ++b) ASSERT_EQ((*scan)->at(a, b), written[1].at(a, b));
  // The model's input is unchanged by the crop.
  EXPECT_EQ(PolarToCartesian(g, 16, needed, kOxfordRangeResolutionM).Convert(**scan),
            PolarToCartesian(g, 16, 300, kOxfordRangeResolutionM).Convert(written[1]));
}

TEST(ScanCacheTest, HitsMissesAndLruEvictionWithinBudget) {
  std::vector<PolarScan> written;
  auto foray = MakeForay(4, &written);
  const size_t one = CroppedScanCache::ScanBytes(CropBins(written[0], 100));
  CroppedScanCache cache(foray, 100, 2 * one);  // room for two scans
  ASSERT_TRUE(cache.Get(0).ok());
  ASSERT_TRUE(cache.Get(1).ok());
  ASSERT_TRUE(cache.Get(0).ok());  // hit; 1 is now least recent
  absl::StatusOr<std::shared_ptr<const PolarScan>> held = cache.Get(1);
  ASSERT_TRUE(held.ok());          // hit; 0 is now least recent
  ASSERT_TRUE(cache.Get(2).ok());  // miss, evicts 0
  CroppedScanCache::Stats s = cache.stats();
  EXPECT_EQ(s.hits, 2);
  EXPECT_EQ(s.misses, 3);
  EXPECT_EQ(s.evictions, 1);
  EXPECT_EQ(s.scans_held, 2u);
  EXPECT_LE(s.bytes_held, 2 * one);
  ASSERT_TRUE(cache.Get(1).ok());
  EXPECT_EQ(cache.stats().hits, 3);  // 1 survived, 0 did not
  ASSERT_TRUE(cache.Get(0).ok());
  EXPECT_EQ(cache.stats().misses, 4);
  // A scan handed out stays valid after its eviction.
  ASSERT_TRUE(cache.Get(3).ok());
  EXPECT_EQ((*held)->at(5, 7), written[1].at(5, 7));

  CroppedScanCache tiny(foray, 100, one / 2);  // nothing fits: served, never kept
  ASSERT_TRUE(tiny.Get(0).ok());
  EXPECT_EQ(tiny.stats().scans_held, 0u);
}

TEST(ScanCacheTest, ConcurrentLoadersDecodeEachScanOnce) {
  std::vector<PolarScan> written;
  auto foray = MakeForay(6, &written);
  CroppedScanCache cache(foray, 0, size_t{64} << 20);
  std::vector<std::thread> threads;
  std::atomic<int> failures{0};
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      for (int round = 0; round < 3; ++round) {
        for (int k = 0; k < 6; ++k) {
          const size_t index = (k + t) % 6;
          auto scan = cache.Get(index);
          if (!scan.ok() || (*scan)->power != written[index].power) ++failures;
        }
      }
    });
  }
  for (auto& th : threads) th.join();
  EXPECT_EQ(failures.load(), 0);
  EXPECT_EQ(cache.stats().misses, 6);
  EXPECT_EQ(cache.stats().hits, 4 * 3 * 6 - 6);
}

TEST(ScanCacheTest, ErrorsAreReturnedNotCached) {
  std::vector<PolarScan> written;
  auto foray = MakeForay(1, &written);
  CroppedScanCache cache(foray, 0, 1 << 20);
  absl::StatusOr<std::shared_ptr<const PolarScan>> missing = cache.Get(5);
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.status().code(), absl::StatusCode::kOutOfRange);
  EXPECT_EQ(cache.stats().scans_held, 0u);
}

}  // namespace
}  // namespace radarplace::radar
