// The sequence filter through turns: onto a crossing road at a junction, and a U-turn
// whose side-on scans look like another place.
#include <cmath>
#include <string>
#include <vector>

#include "gtest/gtest.h"
#include "lib/sequence/sequence_filter.h"
#include "tests/sequence/filter_test_util.h"

namespace radarplace::sequence {
namespace {

using namespace testing;  // the synthetic route and stream (filter_test_util.h)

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
  for (int k = 0; k < 60; ++k) {  // and back
    s -= 2.25;
    scan(s, true, 2.25, 0.0, s);
  }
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

}  // namespace
}  // namespace radarplace::sequence
