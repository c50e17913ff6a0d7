// The route track, the observation model's calibration and SeqSLAM.
#include <cmath>

#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "lib/sequence/observation_model.h"
#include "lib/sequence/route_track.h"
#include "lib/sequence/seqslam.h"
#include "tests/sequence/synthetic_route.h"

namespace radarplace::sequence {
namespace {

using ::testing::HasSubstr;
using testing::MakeRoute;

TEST(RouteTrack, CellsFollowArcLengthNotScanCount) {
  // 50 places 2.25 m apart, then a 20-scan stop at the end.
  auto places = MakeRoute(50);
  for (int k = 0; k < 20; ++k) {
    places.push_back({"teach", places.back().timestamp_us + 250000, places.back().pose});
  }
  auto track = RouteTrack::Build(places);
  ASSERT_TRUE(track.ok()) << track.status();
  // Arc length ≈ 49 × 2.25 m (a little more on the bends) → about 56 cells of 2 m.
  EXPECT_NEAR(track->num_cells(), 56, 2);
  // The stop's places share the last cell, and a cell is scored by at most 8 of them.
  const int64_t last = track->cell_of_place(69);
  EXPECT_EQ(track->cell_of_place(50), last);
  EXPECT_LE(track->places_in_cell(last).size(), 8u);
  for (int64_t c = 0; c < track->num_cells(); ++c) {
    EXPECT_FALSE(track->places_in_cell(c).empty()) << "cell " << c << " has no place to score";
    EXPECT_TRUE(track->twins(c).empty()) << "a single run has no twins";
  }
  EXPECT_TRUE(track->InRun(0, 3));
  EXPECT_FALSE(track->InRun(0, -1));
  EXPECT_FALSE(track->InRun(last, 1));
}

TEST(RouteTrack, RunsOverTheSameRoadAreTwins) {
  auto places = MakeRoute(100, "a");
  const auto b = MakeRoute(100, "b", 2.25, 1.0, /*reversed=*/true, 9'000'000'000);
  places.insert(places.end(), b.begin(), b.end());
  auto track = RouteTrack::Build(places);
  ASSERT_TRUE(track.ok());
  ASSERT_EQ(track->runs().size(), 2u);
  int with_twins = 0;
  for (int64_t c = 0; c < track->runs()[0].num_cells; ++c) {
    for (int64_t t : track->twins(c)) {
      EXPECT_EQ(track->cell(t).run, 1);
      EXPECT_LE(track->CellDistance(c, t), track->options().twin_radius_m);
      // Driven the other way: headings opposite.
      EXPECT_GT(std::abs(std::remainder(track->cell(c).heading - track->cell(t).heading, 2 * M_PI)), 2.5);
    }
    with_twins += !track->twins(c).empty();
  }
  EXPECT_GE(with_twins, track->runs()[0].num_cells - 2);
}

TEST(RouteTrack, RunWithoutPosesIsLaidOutInTime) {
  std::vector<TrackPlace> places;
  for (int k = 0; k < 40; ++k) places.push_back({"blind", 1000 + int64_t{250000} * k, {}});
  TrackOptions o;
  o.nominal_speed_mps = 8;
  auto track = RouteTrack::Build(places, o);
  ASSERT_TRUE(track.ok());
  EXPECT_FALSE(track->runs()[0].has_poses);
  EXPECT_EQ(track->num_cells(), 40);  // 2 m per scan at 8 m/s and 4 Hz
}

TEST(RouteTrack, RejectsBadInput) {
  EXPECT_FALSE(RouteTrack::Build({}).ok());
  auto places = MakeRoute(10);
  places[3].pose.x = NAN;
  auto r = RouteTrack::Build(places);
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(std::string(r.status().message()), HasSubstr("places[3].pose"));
  TrackOptions o;
  o.cell_m = 0;
  r = RouteTrack::Build(MakeRoute(10), o);
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(std::string(r.status().message()), HasSubstr("cell_m"));
}

TEST(ObservationModel, NearPlacesAreEvidenceFarOnesAgainst) {
  const auto places = MakeRoute(300);
  auto track = RouteTrack::Build(places);
  ASSERT_TRUE(track.ok());
  auto model = CalibrateObservation(*track, testing::SyntheticTeach(&places, 0.12));
  ASSERT_TRUE(model.ok()) << model.status();
  EXPECT_LT(model->beta, 0);
  EXPECT_GE(model->positives, 20);
  EXPECT_GE(model->negatives, 20);
  EXPECT_EQ(model->references.size(), 48u);
  // The isotonic ratio: ascending knots, never rising with the distance.
  ASSERT_GE(model->knot_x.size(), 2u);
  for (size_t k = 1; k < model->knot_x.size(); ++k) {
    EXPECT_GT(model->knot_x[k], model->knot_x[k - 1]);
    EXPECT_LE(model->knot_log_ratio[k], model->knot_log_ratio[k - 1]);
  }
  // d_ref is about 1 here: a same-spot distance is evidence for, a far one against.
  EXPECT_GT(model->LogRatio(0.4, 1.0), 1.0);
  EXPECT_LT(model->LogRatio(1.0, 1.0), 0.0);
  EXPECT_LE(model->LogRatio(0.0, 1.0), model->max_log_ratio);
  EXPECT_EQ(model->LogRatio(NAN, 1.0), 0.0);
  EXPECT_EQ(model->LogRatio(0.5, 0.0), 0.0);
  // Scale-free: the same ratios in other units give the same evidence.
  EXPECT_DOUBLE_EQ(model->LogRatio(0.5, 1.0), model->LogRatio(500.0, 1000.0));
  EXPECT_DOUBLE_EQ(ObservationModel::Reference({3, 1, INFINITY, 2}), 2.0);
  EXPECT_DOUBLE_EQ(ObservationModel::Reference({4, 1, 3, 2}), 2.5);
}

TEST(ObservationModel, RefusesDistancesWithoutPlaceInformation) {
  const auto places = MakeRoute(300);
  auto track = RouteTrack::Build(places);
  ASSERT_TRUE(track.ok());
  TeachScorer flat = [](int64_t a, const std::vector<int64_t>& ids, std::vector<float>* out) {
    out->clear();
    for (int64_t j : ids) out->push_back(1.0f + 0.1f * static_cast<float>(testing::PairNoise(a, j)));
    return absl::OkStatus();
  };
  // Pure noise: the slope is about 0 and may come out either side; a positive-only
  // scorer (far looks nearer) must be refused outright.
  TeachScorer inverted = [&places](int64_t a, const std::vector<int64_t>& ids, std::vector<float>* out) {
    out->clear();
    for (int64_t j : ids) {
      out->push_back(static_cast<float>(std::hypot(places[a].pose.x - places[j].pose.x,
                                                    places[a].pose.y - places[j].pose.y) < 20 ? 2.0 : 1.0));
    }
    return absl::OkStatus();
  };
  auto r = CalibrateObservation(*track, inverted);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(std::string(r.status().message()), HasSubstr("no place information"));
  auto noise = CalibrateObservation(*track, flat);
  if (noise.ok()) {
    EXPECT_GT(noise->beta, -3.0) << "noise must not look like strong evidence";
  }
  // A route too short to have far places.
  const auto short_places = MakeRoute(10);
  auto short_track = RouteTrack::Build(short_places);
  ASSERT_TRUE(short_track.ok());
  auto s = CalibrateObservation(*short_track, testing::SyntheticTeach(&short_places, 0.1));
  ASSERT_FALSE(s.ok());
  EXPECT_THAT(std::string(s.status().message()), HasSubstr("too short"));
}

// A diagonal matrix (query k at map k·step) with heavy noise that defeats single scans.
std::vector<float> NoisyDiagonal(int nq, int nm, double step, bool reversed) {
  std::vector<float> d(static_cast<size_t>(nq) * nm);
  for (int i = 0; i < nq; ++i) {
    const double at = reversed ? nm - 1 - i * step : i * step;
    for (int j = 0; j < nm; ++j) {
      const double r = std::abs(j - at);
      d[size_t(i) * nm + j] = static_cast<float>(1.0 - 0.4 * std::exp(-r * r / 8.0) +
                                                 0.5 * testing::PairNoise(i, j));
    }
  }
  return d;
}

double RecallAt1(const std::vector<float>& d, int nq, int nm, double step, bool reversed, int skip) {
  int right = 0;
  for (int i = skip; i < nq; ++i) {
    int best = 0;
    for (int j = 1; j < nm; ++j) best = d[size_t(i) * nm + j] < d[size_t(i) * nm + best] ? j : best;
    const double at = reversed ? nm - 1 - i * step : i * step;
    right += std::abs(best - at) <= 3;
  }
  return double(right) / (nq - skip);
}

TEST(SeqSlam, FindsTheDiagonalThatSingleScansMissInBothDirections) {
  for (bool reversed : {false, true}) {
    const int nq = 150, nm = 240;
    const double step = 1.5;
    const auto d = NoisyDiagonal(nq, nm, step, reversed);
    std::vector<float> s;
    SeqSlamOptions o;
    ASSERT_TRUE(SeqSlamMatrix(d, nq, nm, o, &s).ok());
    const double single = RecallAt1(d, nq, nm, step, reversed, o.window);
    const double seq = RecallAt1(s, nq, nm, step, reversed, o.window);
    EXPECT_LT(single, 0.9) << "the test matrix must defeat single scans";
    EXPECT_GT(seq, 0.95) << (reversed ? "reversed" : "forward");
    EXPECT_GT(seq, single + 0.05);
    // One direction only cannot follow a reversed query.
    if (reversed) {
      o.both_directions = false;
      ASSERT_TRUE(SeqSlamMatrix(d, nq, nm, o, &s).ok());
      EXPECT_LT(RecallAt1(s, nq, nm, step, reversed, o.window), 0.5);
    }
  }
}

TEST(SeqSlam, RejectsBadOptions) {
  std::vector<float> out;
  EXPECT_FALSE(SeqSlamMatrix({1, 2, 3}, 2, 2, {}, &out).ok());
  SeqSlamOptions o;
  o.window = 0;
  auto s = SeqSlamMatrix({1, 2, 3, 4}, 2, 2, o, &out);
  EXPECT_THAT(std::string(s.message()), HasSubstr("window"));
  o = {};
  o.max_velocity = 0.1;
  s = SeqSlamMatrix({1, 2, 3, 4}, 2, 2, o, &out);
  EXPECT_THAT(std::string(s.message()), HasSubstr("velocit"));
}

}  // namespace
}  // namespace radarplace::sequence
