#include "lib/baseline/scan_context.h"

#include <cmath>
#include <random>

#include "gtest/gtest.h"
#include "lib/radar/azimuth_roll.h"

namespace radarplace::baseline {
namespace {

// A 400-azimuth scan whose returns vary smoothly in azimuth (structures a few
// sectors wide, like buildings), so that a roll by a fraction of a sector changes
// the descriptor only slightly.
radar::PolarScan SmoothScan(uint32_t seed, int bins = 400) {
  radar::PolarScan scan = radar::MakeEmptyScan(400, bins, 0.25);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  struct Blob { double az, width, range, depth, power; };
  std::vector<Blob> blobs;
  for (int i = 0; i < 12; ++i) {
    blobs.push_back({u(rng) * 2 * M_PI, 0.1 + 0.3 * u(rng), u(rng) * bins, 5 + 30 * u(rng),
                     80 + 170 * u(rng)});
  }
  for (int a = 0; a < 400; ++a) {
    const double az = 2 * M_PI * a / 400;
    for (int b = 0; b < bins; ++b) {
      double v = 10;  // noise floor
      for (const Blob& bl : blobs) {
        double da = std::abs(az - bl.az);
        da = std::min(da, 2 * M_PI - da);
        v += bl.power * std::exp(-0.5 * std::pow(da / bl.width, 2) -
                                 0.5 * std::pow((b - bl.range) / bl.depth, 2));
      }
      scan.row(a)[b] = static_cast<uint8_t>(std::min(255.0, v));
    }
  }
  return scan;
}

int CircularGap(int a, int b, int n) {
  const int d = std::abs(a - b) % n;
  return std::min(d, n - d);
}

TEST(ScanContext, DescriptorShapeAndRingKey) {
  radar::PolarScan scan = radar::MakeEmptyScan(400, 80, 0.5);
  for (int a = 0; a < 400; ++a) scan.row(a)[79] = 255;  // last bin → last ring only
  auto sc = MakeScanContext(scan);
  ASSERT_TRUE(sc.ok()) << sc.status();
  EXPECT_EQ(sc->cells.size(), 40u * 120u);
  ASSERT_EQ(sc->ring_key.size(), 40u);
  // Ring 39 holds bins 78 and 79: mean power (0 + 255)/2 /255 = 0.5 in every sector.
  EXPECT_NEAR(sc->ring_key[39], 0.5f, 1e-6);
  EXPECT_NEAR(sc->ring_key[0], 0.0f, 1e-6);
  EXPECT_NEAR(sc->cells[39 * 120 + 7], 0.5f, 1e-6);
}

TEST(ScanContext, RejectsTooSmallScans) {
  EXPECT_FALSE(MakeScanContext(radar::MakeEmptyScan(100, 80, 0.5)).ok());  // < 120 azimuths
  EXPECT_FALSE(MakeScanContext(radar::MakeEmptyScan(400, 20, 0.5)).ok());  // < 40 bins
  ScanContextOptions o;
  o.max_range_m = 5;  // 10 bins in range
  EXPECT_FALSE(MakeScanContext(radar::MakeEmptyScan(400, 80, 0.5), o).ok());
}

TEST(ScanContext, RolledScanMatchesItselfAtTheRightShiftForEveryRoll) {
  const radar::PolarScan scan = SmoothScan(1);
  auto base = MakeScanContext(scan);
  ASSERT_TRUE(base.ok());
  for (int r = 0; r < 400; ++r) {
    auto rolled = MakeScanContext(radar::RollAzimuths(scan, r));
    ASSERT_TRUE(rolled.ok());
    const AlignedDistance d = ScanContextDistance(*rolled, *base);
    // The ring key is rotation invariant up to the sector boundaries.
    EXPECT_LT(RingKeyDistance(*rolled, *base), 0.01f) << "roll " << r;
    if (r % 10 == 0) {  // 10 rows = exactly 3 sectors: the descriptor is a pure roll
      EXPECT_NEAR(d.distance, 0.0f, 1e-5) << "roll " << r;
      EXPECT_EQ(d.shift, (r * 120 / 400) % 120) << "roll " << r;
    } else {
      EXPECT_LT(d.distance, 0.01f) << "roll " << r;
      EXPECT_LE(CircularGap(d.shift, static_cast<int>(std::lround(r * 0.3)) % 120, 120), 1)
          << "roll " << r;
    }
  }
}

TEST(ScanContext, DifferentPlacesAreFartherThanRotatedSelves) {
  const radar::PolarScan a = SmoothScan(1), b = SmoothScan(2);
  auto sa = MakeScanContext(a), sb = MakeScanContext(b);
  auto sa_rot = MakeScanContext(radar::RollAzimuths(a, 123));
  ASSERT_TRUE(sa.ok() && sb.ok() && sa_rot.ok());
  EXPECT_GT(ScanContextDistance(*sb, *sa).distance,
            5 * ScanContextDistance(*sa_rot, *sa).distance + 0.02f);
}

TEST(ScanContext, MatrixScoresOnlyRingKeyCandidates) {
  std::vector<ScanContext> map, queries;
  for (uint32_t s = 1; s <= 6; ++s) {
    map.push_back(*MakeScanContext(SmoothScan(s, 120)));
    queries.push_back(*MakeScanContext(radar::RollAzimuths(SmoothScan(s, 120), 37 * s)));
  }
  ScanContextOptions o;
  o.num_candidates = 2;
  o.threads = 2;
  const std::vector<float> m = ScanContextMatrix(queries, map, o);
  ASSERT_EQ(m.size(), 36u);
  for (int i = 0; i < 6; ++i) {
    int finite = 0, best = -1;
    for (int j = 0; j < 6; ++j) {
      if (std::isfinite(m[i * 6 + j])) {
        ++finite;
        if (best < 0 || m[i * 6 + j] < m[i * 6 + best]) best = j;
      }
    }
    EXPECT_EQ(finite, 2) << "query " << i;
    EXPECT_EQ(best, i) << "query " << i;
  }
  o.num_candidates = 0;
  const std::vector<float> all = ScanContextMatrix(queries, map, o);
  for (float v : all) EXPECT_TRUE(std::isfinite(v));
}

TEST(ScanContext, CellBytesRoundTripToTheNearestPowerUnit) {
  const ScanContext a = *MakeScanContext(SmoothScan(11));
  const ScanContext b = *MakeScanContext(SmoothScan(12));
  const std::string bytes = ScanContextCellBytes(a);
  ASSERT_EQ(bytes.size(), a.cells.size());
  auto back = ScanContextFromCellBytes(a.rings, a.sectors, bytes);
  ASSERT_TRUE(back.ok()) << back.status();
  for (size_t c = 0; c < a.cells.size(); ++c) {
    EXPECT_NEAR(back->cells[c], a.cells[c], 0.5 / 255 + 1e-6);
  }
  const ScanContext b_back = *ScanContextFromCellBytes(b.rings, b.sectors, ScanContextCellBytes(b));
  EXPECT_NEAR(ScanContextDistance(*back, b_back).distance, ScanContextDistance(a, b).distance, 2e-3);
  EXPECT_EQ(ScanContextDistance(*back, b_back).shift, ScanContextDistance(a, b).shift);
  EXPECT_NEAR(RingKeyDistance(*back, b_back), RingKeyDistance(a, b), 1e-2);
  auto wrong = ScanContextFromCellBytes(a.rings, a.sectors, bytes.substr(1));
  EXPECT_EQ(wrong.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(wrong.status().message().find("expected 40 × 120 cell bytes, got 4799"),
            std::string::npos)
      << wrong.status().message();
}

TEST(ScanContext, ABareGridDescribesAsItsScan) {
  const radar::PolarScan scan = SmoothScan(13);
  ScanContextOptions o;
  o.max_range_m = 60;
  const ScanContext from_scan = *MakeScanContext(scan, o);
  const ScanContext from_grid = *MakeScanContext(
      PolarPower{scan.power.data(), scan.num_azimuths(), scan.num_bins, scan.range_resolution_m}, o);
  EXPECT_EQ(from_scan.cells, from_grid.cells);
  EXPECT_FALSE(MakeScanContext(PolarPower{nullptr, 400, 400, 0.25}).ok());
  EXPECT_FALSE(MakeScanContext(PolarPower{scan.power.data(), 400, 400, 0}).ok());
}

}  // namespace
}  // namespace radarplace::baseline
