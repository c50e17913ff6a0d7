#include "lib/sequence/sequence_filter.h"

#include <cmath>

#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/sequence/synthetic_route.h"

namespace radarplace::sequence {
namespace {

using ::testing::HasSubstr;
using testing::Drive;
using testing::ErrorM;
using testing::Fixture;
using testing::MakeFixture;
using testing::MakeRoute;
using testing::StreamScan;
using testing::SyntheticScorer;

constexpr int64_t kT0 = 2'000'000'000;

SequenceFilter NewFilter(const Fixture& f, FilterOptions o = {}) {
  auto filter = SequenceFilter::Create(f.track, f.model, "r", o);
  EXPECT_TRUE(filter.ok()) << filter.status();
  return std::move(*filter);
}

// Steps through the stream; query ids are the scan's position so noise differs per scan.
std::vector<Estimate> RunStream(SequenceFilter& filter, const Fixture& f,
                          const std::vector<StreamScan>& stream, double noise = 0.15,
                          uint64_t first_id = 0) {
  std::vector<Estimate> out;
  for (size_t k = 0; k < stream.size(); ++k) {
    SyntheticScorer scorer(&f.places, stream[k].truth, first_id + k, noise);
    auto e = filter.Step(stream[k].input, scorer);
    EXPECT_TRUE(e.ok()) << e.status();
    if (!e.ok()) break;
    out.push_back(*e);
  }
  return out;
}

bool Accepted(const Estimate& e) { return e.state == TrackState::kTracking && e.confidence >= 0.9; }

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

TEST(SequenceFilter, BadInputNamesTheFieldAndLeavesTheBeliefAlone) {
  const Fixture f = MakeFixture(MakeRoute(400));
  const auto stream = Drive(60, 9.0, 60, kT0, /*odometry=*/true);
  SequenceFilter clean = NewFilter(f), dirty = NewFilter(f);
  const auto expected = RunStream(clean, f, stream);
  std::vector<Estimate> got;
  for (size_t k = 0; k < stream.size(); ++k) {
    SyntheticScorer scorer(&f.places, stream[k].truth, k, 0.15);
    if (k == 20) {
      struct Case {
        ScanInput in;
        absl::StatusCode code;
        const char* field;
      };
      std::vector<Case> cases;
      ScanInput bad = stream[k].input;
      bad.odometry_m = std::nan("");
      cases.push_back({bad, absl::StatusCode::kInvalidArgument, "odometry_m"});
      bad.odometry_m = -1.0;
      cases.push_back({bad, absl::StatusCode::kInvalidArgument, "odometry_m"});
      bad.odometry_m = 500.0;  // in 0.25 s
      cases.push_back({bad, absl::StatusCode::kInvalidArgument, "odometry_m"});
      bad = stream[k].input;
      bad.yaw_change_rad = INFINITY;
      cases.push_back({bad, absl::StatusCode::kInvalidArgument, "yaw_change_rad"});
      bad = stream[k].input;
      bad.timestamp_us = stream[k - 1].input.timestamp_us;  // not after the previous scan
      cases.push_back({bad, absl::StatusCode::kInvalidArgument, "timestamp_us"});
      bad.timestamp_us = stream[k - 5].input.timestamp_us;  // backwards
      cases.push_back({bad, absl::StatusCode::kInvalidArgument, "timestamp_us"});
      bad = stream[k].input;
      bad.route_id = "another-route";
      cases.push_back({bad, absl::StatusCode::kFailedPrecondition, "route_id"});
      for (const Case& c : cases) {
        auto e = dirty.Step(c.in, scorer);
        ASSERT_FALSE(e.ok()) << c.field;
        EXPECT_EQ(e.status().code(), c.code) << c.field;
        EXPECT_THAT(std::string(e.status().message()), HasSubstr(c.field));
      }
      EXPECT_EQ(scorer.scored, 0u) << "invalid input must be refused before any scoring";
    }
    auto e = dirty.Step(stream[k].input, scorer);
    ASSERT_TRUE(e.ok()) << e.status();
    got.push_back(*e);
  }
  ASSERT_EQ(got.size(), expected.size());
  for (size_t k = 0; k < got.size(); ++k) {
    EXPECT_EQ(got[k].place, expected[k].place) << k;
    EXPECT_EQ(got[k].confidence, expected[k].confidence) << k;
  }
}

TEST(SequenceFilter, ScorerErrorsLeaveTheBeliefAlone) {
  const Fixture f = MakeFixture(MakeRoute(300));
  const auto stream = Drive(60, 9.0, 30, kT0);
  SequenceFilter clean = NewFilter(f), dirty = NewFilter(f);
  const auto expected = RunStream(clean, f, stream);
  class Failing : public PlaceScorer {
   public:
    absl::StatusOr<std::vector<ScoredPlace>> Nearest(int) override {
      return absl::UnavailableError("index gone");
    }
    absl::Status Score(const std::vector<int64_t>&, std::vector<float>*) override {
      return absl::UnavailableError("index gone");
    }
  } failing;
  for (size_t k = 0; k < stream.size(); ++k) {
    if (k == 12) {
      EXPECT_EQ(dirty.Step(stream[k].input, failing).status().code(), absl::StatusCode::kUnavailable);
    }
    SyntheticScorer scorer(&f.places, stream[k].truth, k, 0.15);
    auto e = dirty.Step(stream[k].input, scorer);
    ASSERT_TRUE(e.ok());
    EXPECT_EQ(e->place, expected[k].place);
    EXPECT_EQ(e->confidence, expected[k].confidence);
  }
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

// Two teach runs crossing at right angles; the vehicle drives along one and turns onto
// the other at the crossing, reporting its yaw change (as radar odometry does) when
// `with_yaw`. Counts the estimates more than 10 m off or on the wrong road: over the
// first `window` scans from the turn on, and over the rest.
struct TurnErrors {
  int window = 0, rest = 0, rest_scans = 0;
};
TurnErrors TurnOntoTheCrossingRoad(bool with_yaw, int window, double junction_share = 0.2) {
  std::vector<TrackPlace> places;
  for (int i = 0; i < 134; ++i) places.push_back({"east", kT0 + int64_t{250000} * i, {2.25 * i, 0, 0}});
  for (int i = 0; i < 134; ++i) {
    places.push_back({"north", kT0 + int64_t{250000} * i, {150, -150 + 2.25 * i, M_PI / 2}});
  }
  const Fixture f = MakeFixture(places);
  std::vector<StreamScan> stream;
  auto scan = [&](double x, double y, double yaw, int k, double yaw_change) {
    StreamScan s;
    s.truth = {x, y, yaw};
    s.input.route_id = "r";
    s.input.timestamp_us = kT0 + int64_t{250000} * k;
    if (k > 0) {
      s.input.odometry_m = 2.25;
      if (with_yaw) s.input.yaw_change_rad = yaw_change;
      s.input.odometry_estimated = true;
    }
    stream.push_back(s);
  };
  int k = 0;
  for (double x = 60; x < 150; x += 2.25) scan(x, 0, 0, k++, 0.0);
  const int turn = k;
  for (int j = 1; j <= 4; ++j) scan(150, 0, j * M_PI / 8, k++, M_PI / 8);  // turning on the spot
  for (double y = 2.25; y < 100; y += 2.25) scan(150, y, M_PI / 2, k++, 0.0);
  FilterOptions options;
  options.junction_share = junction_share;
  SequenceFilter filter = NewFilter(f, options);
  const auto est = RunStream(filter, f, stream, /*noise=*/0.15);
  EXPECT_EQ(est.size(), stream.size());
  TurnErrors e;
  for (size_t i = turn; i < est.size(); ++i) {
    const bool wrong = ErrorM(f, est[i], stream[i].truth) > 10 || f.places[est[i].place].run != "north";
    if (static_cast<int>(i) < turn + window) {
      e.window += wrong;
    } else {
      e.rest += wrong;
      ++e.rest_scans;
    }
  }
  return e;
}

TEST(SequenceFilter, ATurnAtAJunctionMovesTheBeliefOntoTheOtherRoad) {
  const TurnErrors e = TurnOntoTheCrossingRoad(/*with_yaw=*/true, 8);
  EXPECT_LE(e.rest, 2) << "of " << e.rest_scans << " scans after the turn";
}

// The yaw change is what takes the belief round the corner: without it (or without
// junction moves) the filter has only the scans to find the other road, later.
TEST(SequenceFilter, TheTurnsYawTakesTheBeliefOntoTheCrossingRoadAtOnce) {
  const int window = 16;
  const TurnErrors with_yaw = TurnOntoTheCrossingRoad(/*with_yaw=*/true, window);
  const TurnErrors without_yaw = TurnOntoTheCrossingRoad(/*with_yaw=*/false, window);
  const TurnErrors no_junctions = TurnOntoTheCrossingRoad(/*with_yaw=*/true, window, 0.0);
  // Measured: 5 of the 16 (the 4 scans turning on the spot at the crossing, where
  // either road's place is right, and one more) against 9 without the yaw and 10
  // without junction moves.
  EXPECT_LT(with_yaw.window, without_yaw.window);
  EXPECT_LT(with_yaw.window, no_junctions.window);
}

// A U-turn on the road, turning on the spot for 5 s with the yaw change given (as radar
// odometry gives it). Side-on to the road (12 of the 20 turning scans), a scan looks
// like no place near it but like one place 100 m further on. Counts, from the turn on, the
// estimates more than 10 m off, and those of them that were accepted.
struct UTurnErrors {
  int wrong = 0, wrong_accepted = 0, scans = 0;
};
UTurnErrors UTurnPastALookAlike(double turn_rate_rad_s) {
  const Fixture f = MakeFixture(MakeRoute(400));
  std::vector<StreamScan> stream;
  std::vector<radar::Pose2D> seen;  // where each scan looks like it was taken
  auto scan = [&](double s, bool against, double odometry, double yaw_change, double looks_at) {
    StreamScan x;
    x.truth = testing::RoadAt(s, 1.5);
    if (against) x.truth.yaw = std::remainder(x.truth.yaw + M_PI, 2 * M_PI);
    x.input.route_id = "r";
    x.input.timestamp_us = kT0 + int64_t{250000} * static_cast<int64_t>(stream.size());
    if (!stream.empty()) {
      x.input.odometry_m = odometry;
      x.input.yaw_change_rad = yaw_change;
      x.input.odometry_estimated = true;
    }
    stream.push_back(x);
    seen.push_back(testing::RoadAt(looks_at, 1.5));
  };
  double s = 100;
  for (int k = 0; k < 60; ++k, s += 2.25) scan(s, false, 2.25, 0.0, s);
  const int turn = static_cast<int>(stream.size());
  for (int k = 1; k <= 20; ++k) {  // side-on from the 5th to the 16th
    scan(s, k > 10, 0.1, M_PI / 20, k > 4 && k <= 16 ? s + 100 : s);
  }
  for (int k = 0; k < 60; ++k) scan(s -= 2.25, true, 2.25, 0.0, s);
  FilterOptions options;
  options.turn_rate_rad_s = turn_rate_rad_s;
  SequenceFilter filter = NewFilter(f, options);
  UTurnErrors e;
  for (size_t k = 0; k < stream.size(); ++k) {
    SyntheticScorer scorer(&f.places, seen[k], k, 0.15);
    auto est = filter.Step(stream[k].input, scorer);
    EXPECT_TRUE(est.ok()) << est.status();
    if (!est.ok() || static_cast<int>(k) < turn) continue;
    const bool wrong = ErrorM(f, *est, stream[k].truth) > 10;
    e.wrong += wrong;
    e.wrong_accepted += wrong && Accepted(*est);
    ++e.scans;
  }
  return e;
}

// Mid-turn scans weigh less (FilterOptions::turn_rate_rad_s): the belief coasts through
// the turn instead of following the look-alike.
TEST(SequenceFilter, AUTurnsSideOnScansDoNotCaptureTheBelief) {
  const UTurnErrors tempered = UTurnPastALookAlike(0.5);
  const UTurnErrors untempered = UTurnPastALookAlike(0.0);
  // Measured: 5 wrong (none accepted) of the 80 scans from the turn on, against 12 (9
  // of them accepted) without tempering.
  EXPECT_LT(tempered.wrong, untempered.wrong);
  EXPECT_GT(untempered.wrong_accepted, 0) << "the look-alike must be a real trap";
  EXPECT_EQ(tempered.wrong_accepted, 0);
  EXPECT_LE(tempered.wrong, 6) << "of " << tempered.scans;
}

TEST(SequenceFilter, CreateRejectsBadOptions) {
  const Fixture f = MakeFixture(MakeRoute(100));
  FilterOptions o;
  o.max_speed_mps = -1;
  auto r = SequenceFilter::Create(f.track, f.model, "r", o);
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(std::string(r.status().message()), HasSubstr("max_speed_mps"));
  o = {};
  o.tracking_confidence = 1.5;
  r = SequenceFilter::Create(f.track, f.model, "r", o);
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(std::string(r.status().message()), HasSubstr("tracking_confidence"));
  o = {};
  o.estimated_odometry_share = 2;
  r = SequenceFilter::Create(f.track, f.model, "r", o);
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(std::string(r.status().message()), HasSubstr("estimated_odometry_share"));
  o = {};
  o.yaw_sigma_rad = 0;
  r = SequenceFilter::Create(f.track, f.model, "r", o);
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(std::string(r.status().message()), HasSubstr("yaw_sigma_rad"));
  o = {};
  o.junction_share = -0.1;
  r = SequenceFilter::Create(f.track, f.model, "r", o);
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(std::string(r.status().message()), HasSubstr("junction_share"));
  o = {};
  o.turn_rate_rad_s = -1;
  r = SequenceFilter::Create(f.track, f.model, "r", o);
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(std::string(r.status().message()), HasSubstr("turn_rate_rad_s"));
  o.turn_rate_rad_s = 0;  // off
  EXPECT_TRUE(SequenceFilter::Create(f.track, f.model, "r", o).ok());
  EXPECT_FALSE(SequenceFilter::Create(f.track, f.model, "").ok());
  EXPECT_FALSE(SequenceFilter::Create(nullptr, f.model, "r").ok());
}

}  // namespace
}  // namespace radarplace::sequence
