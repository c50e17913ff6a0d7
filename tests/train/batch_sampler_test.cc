// Batch strategies vR / vT / vTR / vTR2 on forays with known timestamps.
#include "lib/train/batch_sampler.h"

#include <cmath>
#include <cstdlib>
#include <map>
#include <set>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace radarplace::train {
namespace {

constexpr int64_t kSecond = 1000000;

// 0..5 s at 4 Hz (21 scans, indices 0..20), 5.125..8 s at 8 Hz (a slow crawl or a stop:
// the radar keeps spinning, indices 21..44), no scans from 8 s to 11 s (dropped), then
// 11..12 s at 4 Hz (indices 45..49).
std::vector<int64_t> KnownTimestamps() {
  std::vector<int64_t> t;
  for (int i = 0; i <= 20; ++i) t.push_back(i * kSecond / 4);
  for (int i = 1; i <= 24; ++i) t.push_back(5 * kSecond + i * kSecond / 8);
  for (int i = 0; i <= 4; ++i) t.push_back(11 * kSecond + i * kSecond / 4);
  return t;
}

double Seconds(const std::vector<int64_t>& t, int i) { return t[i] * 1e-6; }

BatchSampler Make(Strategy s, std::vector<std::vector<int64_t>> t, int batch = 12) {
  auto sampler = BatchSampler::Create(s, {2.0, 6.0}, std::move(t), 400, batch);
  EXPECT_TRUE(sampler.ok()) << sampler.status();
  return *std::move(sampler);
}

TEST(BatchSamplerTest, PositiveWindowIsTimeNotScanCount) {
  const auto t = KnownTimestamps();
  auto s = Make(Strategy::kVT, {t});
  EXPECT_EQ(s.PositiveWindow(0, 0), std::make_pair(1, 9));   // 0.25..2.0 s: 8 scans
  // From 5.0 s (index 20) the 8 Hz stretch gives 16 scans within the same 2 s.
  EXPECT_EQ(s.PositiveWindow(0, 20), std::make_pair(21, 37));
  EXPECT_DOUBLE_EQ(Seconds(t, 36), 7.0);
  // The last scan before the 3 s gap has no later scan within 2 s.
  EXPECT_EQ(Seconds(t, 44), 8.0);
  auto w = s.PositiveWindow(0, 44);
  EXPECT_EQ(w.first, w.second);
  EXPECT_EQ(s.anchor_count(), t.size() - 2);  // index 44 and the last scan cannot anchor
}

TEST(BatchSamplerTest, PartnersLieBetweenDminAndDmax) {
  const auto t = KnownTimestamps();
  auto s = Make(Strategy::kVTR2, {t});
  const auto partners = s.PartnerCandidates(0, 0);
  // 2.0..5.0 s at 4 Hz (13 scans) and 5.125..6.0 s at 8 Hz (8 scans).
  EXPECT_EQ(partners.size(), 21u);
  for (int j : partners) {
    EXPECT_GE(Seconds(t, j), 2.0);
    EXPECT_LE(Seconds(t, j), 6.0);
  }
  // At 11 s: partners 5..9 s back, but only those with a positive window (≤ 7.875 s
  // scans; 8.0 s has none), and nothing later (the foray ends at 12 s).
  for (int j : s.PartnerCandidates(0, 45)) {
    EXPECT_GE(11.0 - Seconds(t, j), 2.0);
    EXPECT_LE(11.0 - Seconds(t, j), 6.0);
    EXPECT_NE(j, 44);
  }
}

TEST(BatchSamplerTest, EachStrategyPairsAsSpecified) {
  const auto t = KnownTimestamps();
  for (Strategy strategy : {Strategy::kVR, Strategy::kVT, Strategy::kVTR, Strategy::kVTR2}) {
    SCOPED_TRACE(StrategyName(strategy));
    auto s = Make(strategy, {t, t});
    bool any_roll = false;
    for (uint64_t seed = 1; seed <= 20; ++seed) {
      const auto plan = s.Sample(seed);
      ASSERT_EQ(plan.anchors.size(), 12u);
      ASSERT_EQ(plan.positives.size(), 12u);
      for (int i = 0; i < 12; ++i) {
        const auto& a = plan.anchors[i];
        const auto& p = plan.positives[i];
        EXPECT_EQ(a.roll, 0);
        EXPECT_EQ(a.foray, p.foray);
        EXPECT_GE(p.roll, 0);
        EXPECT_LT(p.roll, 400);
        any_roll |= p.roll != 0;
        const double dt = Seconds(t, p.scan) - Seconds(t, a.scan);
        if (strategy == Strategy::kVR) {
          EXPECT_EQ(p.scan, a.scan);
        } else {
          EXPECT_GT(dt, 0.0);
          EXPECT_LE(dt, 2.0);
        }
        if (strategy == Strategy::kVT) {
          EXPECT_EQ(p.roll, 0);
        }
      }
      if (strategy == Strategy::kVTR2) {
        for (int q = 0; q < 6; ++q) {
          const auto& x = plan.anchors[2 * q];
          const auto& y = plan.anchors[2 * q + 1];
          EXPECT_EQ(x.foray, y.foray);
          const double gap = std::abs(Seconds(t, x.scan) - Seconds(t, y.scan));
          EXPECT_GE(gap, 2.0);
          EXPECT_LE(gap, 6.0);
        }
      }
    }
    EXPECT_EQ(any_roll, strategy != Strategy::kVT);
  }
}

TEST(BatchSamplerTest, SeededAndRandomInstancesKeptApart) {
  std::vector<int64_t> long_foray;
  for (int i = 0; i < 800; ++i) long_foray.push_back(i * kSecond / 4);  // 200 s
  auto s = Make(Strategy::kVTR, {long_foray});
  const auto a = s.Sample(42);
  const auto b = s.Sample(42);
  const auto c = s.Sample(43);
  EXPECT_EQ(a.anchors, b.anchors);
  EXPECT_EQ(a.positives, b.positives);
  EXPECT_NE(a.anchors, c.anchors);
  for (size_t i = 0; i < a.anchors.size(); ++i) {
    for (size_t j = i + 1; j < a.anchors.size(); ++j) {
      EXPECT_GE(std::abs(a.anchors[i].scan - a.anchors[j].scan), 8) << i << " " << j;
    }
  }
}

TEST(BatchSamplerTest, ShortOrEmptyForaysAreClearErrors) {
  std::vector<int64_t> short_foray;
  for (int i = 0; i < 7; ++i) short_foray.push_back(i * kSecond / 4);  // 1.5 s
  EXPECT_TRUE(BatchSampler::Create(Strategy::kVT, {2, 6}, {short_foray}, 400, 12).ok());
  auto vtr2 = BatchSampler::Create(Strategy::kVTR2, {2, 6}, {short_foray}, 400, 12);
  ASSERT_FALSE(vtr2.ok());
  EXPECT_THAT(std::string(vtr2.status().message()),
              testing::AllOf(testing::HasSubstr("too short"), testing::HasSubstr("vTR2"),
                             testing::HasSubstr("1.50 s")));
  // Scans 3 s apart: no positive within d_min = 2 s.
  auto sparse = BatchSampler::Create(Strategy::kVTR, {2, 6}, {{0, 3 * kSecond, 6 * kSecond}},
                                     400, 12);
  EXPECT_FALSE(sparse.ok());
  EXPECT_TRUE(BatchSampler::Create(Strategy::kVR, {2, 6}, {{0, 3 * kSecond}}, 400, 12).ok());
  EXPECT_FALSE(BatchSampler::Create(Strategy::kVR, {2, 6}, {{}}, 400, 12).ok());
  EXPECT_FALSE(BatchSampler::Create(Strategy::kVR, {2, 6}, {}, 400, 12).ok());
  EXPECT_FALSE(BatchSampler::Create(Strategy::kVR, {3, 2}, {short_foray}, 400, 12).ok());
  EXPECT_FALSE(BatchSampler::Create(Strategy::kVR, {2, 6}, {short_foray}, 400, 1).ok());
  EXPECT_FALSE(BatchSampler::Create(Strategy::kVR, {2, 6}, {{5, 5}}, 400, 12).ok());
  EXPECT_FALSE(ParseStrategy("vX").ok());
  EXPECT_EQ(*ParseStrategy("vTR2"), Strategy::kVTR2);
}

}  // namespace
}  // namespace radarplace::train

namespace radarplace::train {
namespace {

TEST(BatchSamplerTest, OffsetsShiftOnlyPositivesWithinTheBound) {
  auto plain = BatchSampler::Create(Strategy::kVTR2, {2.0, 6.0}, {KnownTimestamps()}, 400, 12);
  auto shifted = BatchSampler::Create(Strategy::kVTR2, {2.0, 6.0}, {KnownTimestamps()}, 400, 12, 3);
  ASSERT_TRUE(plain.ok() && shifted.ok());
  std::set<std::pair<int, int>> seen;
  for (uint64_t seed = 1; seed <= 20; ++seed) {
    const auto a = plain->Sample(seed), b = shifted->Sample(seed);
    for (size_t i = 0; i < a.anchors.size(); ++i) {
      EXPECT_EQ(a.positives[i].dx, 0);
      EXPECT_EQ(a.positives[i].dy, 0);
      EXPECT_EQ(b.anchors[i].dx, 0);
      EXPECT_EQ(b.anchors[i].dy, 0);
      EXPECT_LE(std::abs(b.positives[i].dx), 3);
      EXPECT_LE(std::abs(b.positives[i].dy), 3);
      seen.insert({b.positives[i].dx, b.positives[i].dy});
    }
  }
  EXPECT_GT(seen.size(), 30u);  // most of the 49 shifts occur
  EXPECT_FALSE(BatchSampler::Create(Strategy::kVT, {2.0, 6.0}, {KnownTimestamps()}, 400, 12, -1).ok());
}

TEST(BatchSamplerTest, OneForayPerBatchDrawsEveryInstanceFromOneForay) {
  auto sampler = BatchSampler::Create(Strategy::kVTR2, {2.0, 6.0},
                                      {KnownTimestamps(), KnownTimestamps(), KnownTimestamps()},
                                      400, 6, 0, /*one_foray_per_batch=*/true);
  ASSERT_TRUE(sampler.ok()) << sampler.status();
  std::set<int> forays_seen;
  for (uint64_t seed = 1; seed <= 30; ++seed) {
    const auto plan = sampler->Sample(seed);
    const int f = plan.anchors[0].foray;
    forays_seen.insert(f);
    for (size_t i = 0; i < plan.anchors.size(); ++i) {
      EXPECT_EQ(plan.anchors[i].foray, f);
      EXPECT_EQ(plan.positives[i].foray, f);
    }
  }
  EXPECT_EQ(forays_seen.size(), 3u);  // every foray gets batches
}

// Three drives along one straight road at 4 Hz: foray 0 east at 2 m per scan, foray 1
// east 0.5 m to the side with a 10° heading wobble, foray 2 in another area (same
// coordinates, another city).
struct ThreeDrives {
  std::vector<std::vector<int64_t>> times;
  CrossDrivePositives cross;
};

ThreeDrives MakeThreeDrives() {
  ThreeDrives d;
  for (int f = 0; f < 3; ++f) {
    std::vector<int64_t> t;
    std::vector<radar::Pose2D> poses;
    for (int i = 0; i < 200; ++i) {
      t.push_back(i * kSecond / 4);
      const double yaw = f == 1 ? 10 * M_PI / 180 : 0.0;
      poses.push_back({2.0 * i, f == 1 ? 0.5 : 0.0, yaw});
    }
    d.times.push_back(t);
    d.cross.poses.push_back(poses);
  }
  d.cross.area = {0, 0, 1};
  d.cross.radius_m = 3;
  d.cross.share = 1.0;
  return d;
}

TEST(BatchSamplerTest, CrossDriveCandidatesAreOtherDrivesOfTheAreaTurnedToTheAnchor) {
  auto d = MakeThreeDrives();
  auto s = BatchSampler::Create(Strategy::kVT, {2.0, 6.0}, d.times, 400, 8, 0, false, d.cross);
  ASSERT_TRUE(s.ok()) << s.status();
  // Scan 50 of foray 0 is at x = 100: foray 1's scans 49, 50 and 51 lie within 3 m
  // (0.5 m to the side); foray 2 is another area, foray 0 itself is not another drive.
  const auto& c = s->CrossDriveCandidates(0, 50);
  ASSERT_EQ(c.size(), 3u);
  for (const auto& spec : c) {
    EXPECT_EQ(spec.foray, 1);
    EXPECT_GE(spec.scan, 49);
    EXPECT_LE(spec.scan, 51);
    // Foray 1 heads 10° further round: rolled by +10° of the 400 rows, so content at a
    // world bearing lands on foray 0's row for it.
    EXPECT_EQ(spec.roll, 11);
  }
  EXPECT_EQ(s->CrossDriveCandidates(1, 50).front().roll, -11);
  EXPECT_TRUE(s->CrossDriveCandidates(2, 50).empty());
  // Every positive comes from the other drive (share 1), unrolled vT otherwise.
  for (uint64_t seed = 0; seed < 20; ++seed) {
    const auto plan = s->Sample(seed);
    for (size_t i = 0; i < plan.anchors.size(); ++i) {
      const auto& a = plan.anchors[i];
      const auto& p = plan.positives[i];
      if (a.foray == 2) {
        EXPECT_EQ(p.foray, 2);
        EXPECT_GT(p.scan, a.scan);
      } else {
        EXPECT_EQ(p.foray, 1 - a.foray);
        EXPECT_LE(std::abs(p.scan - a.scan), 1);
      }
    }
  }
}

TEST(BatchSamplerTest, CrossDriveInstancesOfABatchAreApartInSpace) {
  auto d = MakeThreeDrives();
  d.cross.negative_separation_m = 25;
  auto s = BatchSampler::Create(Strategy::kVT, {2.0, 6.0}, d.times, 400, 8, 0, false, d.cross);
  ASSERT_TRUE(s.ok()) << s.status();
  int close = 0;
  for (uint64_t seed = 0; seed < 50; ++seed) {
    const auto plan = s->Sample(seed);
    for (size_t i = 0; i < plan.anchors.size(); ++i) {
      for (size_t j = i + 1; j < plan.anchors.size(); ++j) {
        const auto& a = plan.anchors[i];
        const auto& b = plan.anchors[j];
        if (d.cross.area[a.foray] != d.cross.area[b.foray]) continue;
        close += std::abs(d.cross.poses[a.foray][a.scan].x - d.cross.poses[b.foray][b.scan].x) < 25;
      }
    }
  }
  // The road is 400 m long, so 8 instances fit 25 m apart; 32 tries rarely fail.
  EXPECT_LE(close, 2);
}

TEST(BatchSamplerTest, CrossDriveNeedsAPosePerScan) {
  auto d = MakeThreeDrives();
  d.cross.poses[1].pop_back();
  auto s = BatchSampler::Create(Strategy::kVT, {2.0, 6.0}, d.times, 400, 8, 0, false, d.cross);
  EXPECT_THAT(std::string(s.status().message()),
              testing::AllOf(testing::HasSubstr("foray 1"), testing::HasSubstr("199 poses")));
  d = MakeThreeDrives();
  d.cross.share = 1.5;
  s = BatchSampler::Create(Strategy::kVT, {2.0, 6.0}, d.times, 400, 8, 0, false, d.cross);
  EXPECT_THAT(std::string(s.status().message()), testing::HasSubstr("share"));
}


// Look-alikes: anchor a's list names anchors 60 scans (120 m) further along foray 0, so
// every batch that draws one of them as a look-alike holds both, and plans without
// look-alikes are those of a sampler never given any.
TEST(BatchSamplerTest, LookAlikesJoinTheirInstanceInABatch) {
  auto d = MakeThreeDrives();
  d.cross.negative_separation_m = 25;
  auto plain = BatchSampler::Create(Strategy::kVT, {2.0, 6.0}, d.times, 400, 8, 0, true, d.cross);
  auto s = BatchSampler::Create(Strategy::kVT, {2.0, 6.0}, d.times, 400, 8, 0, true, d.cross);
  ASSERT_TRUE(s.ok() && plain.ok());
  const auto& anchors = s->anchors();
  std::map<std::pair<int, int>, int> index;
  for (size_t a = 0; a < anchors.size(); ++a) index[anchors[a]] = static_cast<int>(a);
  std::vector<std::vector<int>> lists(anchors.size());
  for (size_t a = 0; a < anchors.size(); ++a) {
    const auto [f, i] = anchors[a];
    for (int step : {60, 61}) {
      auto it = index.find({f, i + step});
      if (it != index.end()) lists[a].push_back(it->second);
    }
  }
  ASSERT_TRUE(s->SetLookAlikes(lists, 0.0).ok());
  for (uint64_t seed = 0; seed < 5; ++seed) {
    EXPECT_EQ(s->Sample(seed).anchors, plain->Sample(seed).anchors) << "share 0 is off";
  }
  ASSERT_TRUE(s->SetLookAlikes(lists, 0.5).ok());
  int paired = 0, batches_with_pairs = 0;
  for (uint64_t seed = 0; seed < 50; ++seed) {
    const auto plan = s->Sample(seed);
    ASSERT_EQ(plan.anchors.size(), 8u);
    int here = 0;
    for (size_t i = 0; i < plan.anchors.size(); ++i) {
      for (size_t j = 0; j < plan.anchors.size(); ++j) {
        const auto& a = plan.anchors[i];
        const auto& b = plan.anchors[j];
        here += a.foray == b.foray && (b.scan - a.scan == 60 || b.scan - a.scan == 61);
        // Look-alikes keep the batch's separation in space too.
        if (i < j && d.cross.area[a.foray] == d.cross.area[b.foray] && a.foray == b.foray) {
          EXPECT_GE(std::abs(d.cross.poses[a.foray][a.scan].x - d.cross.poses[b.foray][b.scan].x),
                    25 - 1e-9);
        }
      }
    }
    paired += here;
    batches_with_pairs += here > 0;
  }
  // A share of 0.5 of 8 is at most 4 look-alikes per batch. An instance in the road's
  // last 120 m has none, and an instance's two look-alikes are 0.25 s apart, so only one
  // of them joins: about 2.8 per batch expected; a random pair 60 scans apart is rare.
  EXPECT_GE(batches_with_pairs, 45);
  EXPECT_GE(paired, 100);
  EXPECT_LE(paired, 4 * 50 + 10);
}

TEST(BatchSamplerTest, LookAlikesAreCheckedAndNeedPoses) {
  auto d = MakeThreeDrives();
  auto s = BatchSampler::Create(Strategy::kVT, {2.0, 6.0}, d.times, 400, 8, 0, false, d.cross);
  ASSERT_TRUE(s.ok());
  const size_t n = s->anchors().size();
  EXPECT_THAT(std::string(s->SetLookAlikes(std::vector<std::vector<int>>(n - 1), 0.5).message()),
              testing::HasSubstr("a list for each of the"));
  std::vector<std::vector<int>> self(n);
  self[3] = {3};
  EXPECT_THAT(std::string(s->SetLookAlikes(self, 0.5).message()),
              testing::HasSubstr("anchor 3: index 3 is not another anchor"));
  EXPECT_THAT(std::string(s->SetLookAlikes(std::vector<std::vector<int>>(n), 1.0).message()),
              testing::HasSubstr("look-alike share"));
  auto no_poses = Make(Strategy::kVT, d.times, 8);
  EXPECT_THAT(std::string(no_poses.SetLookAlikes(
                  std::vector<std::vector<int>>(no_poses.anchors().size()), 0.5).message()),
              testing::HasSubstr("ground-truth poses"));
}

}  // namespace
}  // namespace radarplace::train
