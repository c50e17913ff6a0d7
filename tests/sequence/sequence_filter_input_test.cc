// The sequence filter refuses bad input and scorer failures with the field named and
// the belief untouched, and refuses bad options.
#include <cmath>
#include <string>
#include <vector>

#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "lib/sequence/sequence_filter.h"
#include "tests/sequence/filter_test_util.h"

namespace radarplace::sequence {
namespace {

using ::testing::HasSubstr;
using namespace testing;  // the synthetic route and stream (filter_test_util.h)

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
