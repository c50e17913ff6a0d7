#include "lib/sequence/sequence_filter.h"

#include <cmath>

#include "gtest/gtest.h"
#include "tests/sequence/filter_test_util.h"

namespace radarplace::sequence {
namespace {

using namespace testing;  // the synthetic route and stream (filter_test_util.h)

// How often a single scan's nearest place is right: the tests' streams must be hard.
double SingleScanRecall(const Fixture& f, const std::vector<StreamScan>& stream) {
  int right = 0;
  for (size_t k = 0; k < stream.size(); ++k) {
    SyntheticScorer scorer(&f.places, stream[k].truth, k, 0.15);
    const auto top = *scorer.Nearest(1);
    const auto& p = f.places[top[0].place].pose;
    right += std::hypot(p.x - stream[k].truth.x, p.y - stream[k].truth.y) <= 10 ? 1 : 0;
  }
  return double(right) / stream.size();
}

TEST(SequenceFilter, TracksAForwardDriveThatSingleScansOftenMiss) {
  const Fixture f = MakeFixture(MakeRoute(400));
  const auto stream = Drive(60, 9.0, 200, kT0);
  SequenceFilter filter = NewFilter(f);
  const auto est = RunStream(filter, f, stream);
  ASSERT_EQ(est.size(), stream.size());
  int right = 0, accepted = 0, accepted_wrong = 0;
  for (size_t k = 15; k < est.size(); ++k) {
    const bool ok = ErrorM(f, est[k], stream[k].truth) <= 10;
    right += ok;
    accepted += Accepted(est[k]);
    accepted_wrong += Accepted(est[k]) && !ok;
    EXPECT_EQ(est[k].direction, Direction::kWith) << k;
  }
  const double recall = double(right) / (est.size() - 15);
  EXPECT_GE(recall, 0.98);
  EXPECT_GT(recall, SingleScanRecall(f, stream) + 0.05);
  EXPECT_GE(accepted, 0.9 * (est.size() - 15));
  EXPECT_EQ(accepted_wrong, 0);
}

TEST(SequenceFilter, KidnappedVehicleIsReFoundWithinTenScans) {
  const Fixture f = MakeFixture(MakeRoute(400));
  auto stream = Drive(40, 9.0, 60, kT0);
  const auto second = Drive(620, 9.0, 60, kT0 + 60 * 250000);  // 500 m further on
  stream.insert(stream.end(), second.begin(), second.end());
  SequenceFilter filter = NewFilter(f);
  const auto est = RunStream(filter, f, stream);
  ASSERT_EQ(est.size(), stream.size());
  ASSERT_LE(ErrorM(f, est[59], stream[59].truth), 10) << "tracked before the splice";
  int found_at = -1;
  for (int k = 60; k < static_cast<int>(est.size()); ++k) {
    if (ErrorM(f, est[k], stream[k].truth) <= 10 && est[k].state == TrackState::kTracking) {
      found_at = k - 60;
      break;
    }
  }
  ASSERT_GE(found_at, 0) << "never re-found";
  EXPECT_LE(found_at, 10);
  for (int k = 60 + found_at + 5; k < static_cast<int>(est.size()); ++k) {
    EXPECT_LE(ErrorM(f, est[k], stream[k].truth), 10) << k;
  }
}

TEST(SequenceFilter, DetourGoesOffRouteAcceptsNothingThereAndComesBack) {
  const Fixture f = MakeFixture(MakeRoute(400));
  auto stream = Drive(40, 9.0, 50, kT0);
  // A side street: away from the road at 9 m/s for 60 scans (to 135 m off it).
  const radar::Pose2D exit = testing::RoadAt(40 + 9.0 * 0.25 * 50);
  for (int k = 0; k < 60; ++k) {
    StreamScan s;
    const double away = 9.0 * 0.25 * (k + 1);
    s.truth = {exit.x - away * std::sin(exit.yaw), exit.y + away * std::cos(exit.yaw), exit.yaw + 1.57};
    s.on_route = false;
    s.input.route_id = "r";
    s.input.timestamp_us = kT0 + (50 + k) * int64_t{250000};
    stream.push_back(s);
  }
  // Back onto the route elsewhere (the side street joins it further on).
  const auto back = Drive(500, 9.0, 60, kT0 + 110 * 250000);
  stream.insert(stream.end(), back.begin(), back.end());
  SequenceFilter filter = NewFilter(f);
  const auto est = RunStream(filter, f, stream);
  ASSERT_EQ(est.size(), stream.size());
  int off = 0;
  for (int k = 50; k < 110; ++k) {
    // Within 25 m of the route an estimate at the exit is still right; beyond, nothing
    // may be accepted.
    if (Accepted(est[k])) {
      EXPECT_LE(ErrorM(f, est[k], stream[k].truth), 25) << "accepted a wrong estimate at scan " << k;
    }
    off += est[k].state == TrackState::kOffRoute;
  }
  EXPECT_GE(off, 45) << "most of the detour should read off-route";
  for (int k = 70; k < 110; ++k) EXPECT_EQ(est[k].state, TrackState::kOffRoute) << k;
  int found_at = -1;
  for (int k = 110; k < static_cast<int>(est.size()); ++k) {
    if (est[k].state == TrackState::kTracking && ErrorM(f, est[k], stream[k].truth) <= 10) {
      found_at = k - 110;
      break;
    }
  }
  EXPECT_GE(found_at, 0);
  EXPECT_LE(found_at, 10);
}

TEST(SequenceFilter, TracksThroughAUTurn) {
  const Fixture f = MakeFixture(MakeRoute(400));
  auto stream = Drive(100, 9.0, 80, kT0);  // to s = 280
  const double turn_at = 100 + 9.0 * 0.25 * 79;
  // Slow down, stand for 2 s, and drive back.
  auto stop = Drive(turn_at, 0.0, 8, kT0 + 80 * 250000);
  stream.insert(stream.end(), stop.begin(), stop.end());
  const auto back = Drive(turn_at, -9.0, 80, kT0 + 88 * 250000);
  stream.insert(stream.end(), back.begin(), back.end());
  SequenceFilter filter = NewFilter(f);
  const auto est = RunStream(filter, f, stream);
  ASSERT_EQ(est.size(), stream.size());
  int wrong = 0, against = 0;
  for (size_t k = 15; k < est.size(); ++k) wrong += ErrorM(f, est[k], stream[k].truth) > 10;
  for (size_t k = 88 + 12; k < est.size(); ++k) against += est[k].direction == Direction::kAgainst;
  EXPECT_LE(wrong, 3) << "the U-turn must not lose the vehicle";
  EXPECT_GE(against, static_cast<int>(est.size()) - 88 - 12 - 3);
  // Yaw from the estimate follows the vehicle's heading after the turn.
  const Estimate& last = est.back();
  EXPECT_LT(std::abs(std::remainder(last.pose.yaw - stream.back().truth.yaw, 2 * M_PI)), 0.5);
}

TEST(SequenceFilter, OdometryKeepsTrackWhenObservationsAreWeak) {
  const Fixture f = MakeFixture(MakeRoute(400));
  const auto stream = Drive(60, 11.0, 160, kT0, /*odometry=*/true);
  SequenceFilter filter = NewFilter(f);
  const auto est = RunStream(filter, f, stream, /*noise=*/0.3);
  int right = 0;
  for (size_t k = 20; k < est.size(); ++k) right += ErrorM(f, est[k], stream[k].truth) <= 10;
  EXPECT_GE(right, 0.95 * (est.size() - 20));
}

TEST(SequenceFilter, ReplayAndRestoredStateGiveIdenticalEstimates) {
  const Fixture f = MakeFixture(MakeRoute(400));
  auto stream = Drive(40, 9.0, 50, kT0);
  const auto more = Drive(500, -7.0, 50, kT0 + 50 * 250000);
  stream.insert(stream.end(), more.begin(), more.end());
  SequenceFilter a = NewFilter(f), b = NewFilter(f);
  std::vector<Estimate> ea = RunStream(a, f, stream), eb = RunStream(b, f, stream);
  // Interrupted at scan 37: state saved, a fresh filter restores it and goes on.
  SequenceFilter c = NewFilter(f);
  std::vector<StreamScan> head(stream.begin(), stream.begin() + 37), tail(stream.begin() + 37, stream.end());
  auto ec = RunStream(c, f, head);
  const std::string saved = c.SaveState();
  SequenceFilter d = NewFilter(f);
  ASSERT_TRUE(d.RestoreState(saved).ok());
  const auto tail_est = RunStream(d, f, tail, 0.15, 37);
  ec.insert(ec.end(), tail_est.begin(), tail_est.end());
  ASSERT_EQ(ea.size(), stream.size());
  ASSERT_EQ(ec.size(), stream.size());
  for (size_t k = 0; k < ea.size(); ++k) {
    for (const std::vector<Estimate>* other : {&eb, &ec}) {
      const Estimate& x = ea[k];
      const Estimate& y = (*other)[k];
      EXPECT_EQ(x.place, y.place) << k;
      EXPECT_EQ(x.confidence, y.confidence) << k;  // bit-identical
      EXPECT_EQ(x.off_route, y.off_route) << k;
      EXPECT_EQ(x.state, y.state) << k;
      EXPECT_EQ(x.direction, y.direction) << k;
      EXPECT_EQ(x.sequence, y.sequence) << k;
    }
  }
  // Damaged or foreign state is refused and leaves the filter as it was.
  std::string broken = saved;
  broken[broken.size() / 2] ^= 0x40;
  EXPECT_EQ(d.RestoreState(broken).code(), absl::StatusCode::kDataLoss);
  EXPECT_EQ(d.RestoreState(saved.substr(0, 20)).code(), absl::StatusCode::kDataLoss);
  auto other_route = SequenceFilter::Create(f.track, f.model, "other");
  ASSERT_TRUE(other_route.ok());
  EXPECT_EQ(other_route->RestoreState(saved).code(), absl::StatusCode::kFailedPrecondition);
}

TEST(SequenceFilter, ConfidentCostDoesNotGrowWithTheRoute) {
  double scored[2];
  int idx = 0;
  for (int n : {1000, 20000}) {
    const Fixture f = MakeFixture(MakeRoute(n));
    const auto stream = Drive(100, 9.0, 120, kT0);
    SequenceFilter filter = NewFilter(f);
    const auto est = RunStream(filter, f, stream);
    double sum = 0;
    int count = 0, global = 0;
    for (size_t k = 40; k < est.size(); ++k) {
      ASSERT_EQ(est[k].state, TrackState::kTracking) << n << " places, scan " << k;
      if (est[k].global_search) {
        ++global;
        continue;
      }
      sum += est[k].scored_places;
      ++count;
    }
    EXPECT_LE(global, (est.size() - 40) / 4) << "global searches should be periodic once tracking";
    scored[idx++] = sum / count;
    EXPECT_LT(filter.num_hypotheses(), 2000u);
    EXPECT_LT(filter.MemoryBytes(), 64u * 1024);
  }
  EXPECT_LT(scored[0], 200);
  EXPECT_LT(scored[1], 1.25 * scored[0]) << "local scoring must not grow with the route";
}

TEST(SequenceFilter, MultiRunRouteCountsTwinsAsOneLocation) {
  // Two teach runs over the same road in opposite directions, 1 m apart.
  auto places = MakeRoute(300, "east");
  const auto west = MakeRoute(300, "west", 2.25, 1.0, /*reversed=*/true, 5'000'000'000);
  places.insert(places.end(), west.begin(), west.end());
  const Fixture f = MakeFixture(places);
  ASSERT_EQ(f.track->runs().size(), 2u);
  const auto stream = Drive(80, 9.0, 120, kT0);
  SequenceFilter filter = NewFilter(f);
  const auto est = RunStream(filter, f, stream);
  int right = 0, confident = 0;
  for (size_t k = 20; k < est.size(); ++k) {
    right += ErrorM(f, est[k], stream[k].truth) <= 10;
    confident += est[k].confidence >= 0.9;
  }
  EXPECT_GE(right, 0.97 * (est.size() - 20));
  // Belief split between the runs still counts as one confident location.
  EXPECT_GE(confident, 0.9 * (est.size() - 20));
}

TEST(SequenceFilter, EstimatedOdometryKeepsTrackWhenObservationsAreWeak) {
  const Fixture f = MakeFixture(MakeRoute(400));
  auto stream = Drive(60, 11.0, 160, kT0, /*odometry=*/true);
  for (StreamScan& s : stream) s.input.odometry_estimated = s.input.odometry_m.has_value();
  // A registration that locked onto the wrong structure: 30 m in 0.25 s is dropped (the
  // scan moves by its timestamp), not refused as the vehicle's bad input would be.
  stream[90].input.odometry_m = 30.0;
  SequenceFilter filter = NewFilter(f);
  const auto est = RunStream(filter, f, stream, /*noise=*/0.3);
  int right = 0;
  for (size_t k = 20; k < est.size(); ++k) right += ErrorM(f, est[k], stream[k].truth) <= 10;
  EXPECT_GE(right, 0.95 * (est.size() - 20));
  // The estimate says which scan's odometry was not used, and only that one.
  for (size_t k = 0; k < est.size(); ++k) EXPECT_EQ(est[k].odometry_dropped, k == 90) << k;
}

}  // namespace
}  // namespace radarplace::sequence
