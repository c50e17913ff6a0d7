// LocalizeStream with the sequence filter: a stream driven along a route gets an
// estimate that tracks it and is accepted from its confidence; the same stream replayed
// gets bit-identical estimates; bad odometry and a change of route end the stream with
// the field named; LocalizeScan stays memoryless.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "tests/radar/scene_images.h"
#include "tests/server/test_support.h"

namespace radarplace::server::testing {
namespace {

constexpr int kPlaces = 160;
constexpr double kSpacingM = 2.0;

// What place i looks like: places come in groups of four (8 m) that share a scene, so
// near places look alike and far ones do not; `seed` varies the speckle.
v1::Scan SceneScan(int i, int64_t timestamp_us, uint64_t seed) {
  return MakeScan(500 + i / 4, timestamp_us, 30, seed * 100000 + i);
}

grpc::Status UploadLine(v1::MapService::Stub& stub, const std::string& route_id) {
  auto context = Context();
  v1::UploadTeachRunResponse response;
  auto writer = stub.UploadTeachRun(context.get(), &response);
  v1::UploadTeachRunRequest header;
  header.mutable_header()->set_route_id(route_id);
  header.mutable_header()->set_run_name("teach");
  writer->Write(header);
  for (int i = 0; i < kPlaces; ++i) {
    v1::UploadTeachRunRequest message;
    message.mutable_place()->mutable_pose()->set_x_m(kSpacingM * i);
    *message.mutable_place()->mutable_scan() = SceneScan(i, PlaceTime(i), 1);
    if (!writer->Write(message)) break;
  }
  writer->WritesDone();
  return writer->Finish();
}

v1::LocalizeRequest Drive(const std::string& route_id, int place, int step) {
  v1::LocalizeRequest request;
  request.set_route_id(route_id);
  *request.mutable_scan() = SceneScan(place, 2'000'000'000'000'000 + step * 250'000LL, 2);
  request.mutable_odometry()->set_distance_m(step == 0 ? 0.0 : kSpacingM);
  return request;
}

// Streams `requests`; returns the responses and the final status.
grpc::Status Stream(TestServer& t, const std::vector<v1::LocalizeRequest>& requests,
                    std::vector<v1::LocalizeResponse>* responses) {
  auto context = Context();
  auto stream = t.map().LocalizeStream(context.get());
  for (const auto& r : requests) {
    if (!stream->Write(r)) break;
  }
  stream->WritesDone();
  v1::LocalizeResponse response;
  while (stream->Read(&response)) responses->push_back(response);
  return stream->Finish();
}

class StreamSequenceTest : public ::testing::Test {
 protected:
  void SetUp() override {
    server_ = TestServer::Start();
    ASSERT_NE(server_, nullptr);
    ASSERT_TRUE(UploadLine(server_->map(), "line").ok());
  }
  std::unique_ptr<TestServer> server_;
};

TEST_F(StreamSequenceTest, TracksADriveAndAcceptsFromConfidence) {
  std::vector<v1::LocalizeRequest> drive;
  for (int k = 0; k < 60; ++k) drive.push_back(Drive("line", 40 + k, k));
  std::vector<v1::LocalizeResponse> responses;
  ASSERT_TRUE(Stream(*server_, drive, &responses).ok());
  ASSERT_EQ(responses.size(), drive.size());
  int accepted = 0, correct_accepted = 0, tracked_late = 0;
  for (size_t k = 0; k < responses.size(); ++k) {
    const v1::LocalizeResponse& r = responses[k];
    ASSERT_TRUE(r.has_estimate()) << k;
    const double truth = kSpacingM * (40 + static_cast<int>(k));
    const bool correct = std::fabs(r.estimate().pose().x_m() - truth) <= 10.0;
    EXPECT_GE(r.estimate().confidence(), 0.0);
    EXPECT_LE(r.estimate().confidence(), 1.0);
    if (r.accepted()) {
      ++accepted;
      correct_accepted += correct;
      EXPECT_EQ(r.estimate().state(), v1::TRACK_STATE_TRACKING);
      EXPECT_GE(r.estimate().confidence(), 0.9);
    } else {
      EXPECT_NE(r.reason().find("sequence"), std::string::npos) << r.reason();
    }
    if (k >= 20 && r.estimate().state() == v1::TRACK_STATE_TRACKING && correct) ++tracked_late;
  }
  EXPECT_GE(tracked_late, 35) << "of the last 40 scans";
  EXPECT_GE(accepted, 30);
  EXPECT_EQ(correct_accepted, accepted);
  EXPECT_EQ(responses.back().estimate().direction(), v1::TRACK_DIRECTION_WITH);

  // Unary calls carry no estimate.
  v1::LocalizeResponse unary;
  ASSERT_TRUE(server_->map().LocalizeScan(Context().get(), drive[10], &unary).ok());
  EXPECT_FALSE(unary.has_estimate());
}

TEST_F(StreamSequenceTest, AReplayedStreamGetsIdenticalEstimates) {
  std::vector<v1::LocalizeRequest> drive;
  for (int k = 0; k < 30; ++k) drive.push_back(Drive("line", 100 - k, k));  // against
  std::vector<v1::LocalizeResponse> first, second;
  ASSERT_TRUE(Stream(*server_, drive, &first).ok());
  ASSERT_TRUE(Stream(*server_, drive, &second).ok());
  ASSERT_EQ(first.size(), second.size());
  for (size_t k = 0; k < first.size(); ++k) {
    EXPECT_EQ(first[k].estimate().place_index(), second[k].estimate().place_index()) << k;
    EXPECT_EQ(first[k].estimate().confidence(), second[k].estimate().confidence()) << k;
    EXPECT_EQ(first[k].accepted(), second[k].accepted()) << k;
  }
  EXPECT_EQ(first.back().estimate().direction(), v1::TRACK_DIRECTION_AGAINST);

  // After a restart on the same data: the same estimates again.
  TestServerOptions same;
  same.data_dir = server_->data_dir();
  server_.reset();
  server_ = TestServer::Start(same);
  ASSERT_NE(server_, nullptr);
  std::vector<v1::LocalizeResponse> third;
  ASSERT_TRUE(Stream(*server_, drive, &third).ok());
  ASSERT_EQ(third.size(), first.size());
  for (size_t k = 0; k < first.size(); ++k) {
    EXPECT_EQ(third[k].estimate().place_index(), first[k].estimate().place_index()) << k;
    EXPECT_EQ(third[k].estimate().confidence(), first[k].estimate().confidence()) << k;
  }
}

// A stream that sends no odometry gets radar odometry: the server registers each
// Cartesian scan against the stream's previous one and reports what it estimated.
TEST_F(StreamSequenceTest, StreamsWithoutOdometryGetRadarOdometry) {
  const int width = static_cast<int>(server_->embedder().info().width);
  const double mpp = server_->embedder().info().metres_per_pixel;
  const auto scene = testing_util::RandomScene(300, 400, 5);
  std::vector<v1::LocalizeRequest> drive;
  for (int k = 0; k < 6; ++k) {
    const std::vector<float> image = testing_util::RenderScene(scene, 4.0 * k, 0, 0, width, mpp);
    v1::LocalizeRequest r;
    r.set_route_id("line");
    v1::CartesianImage* c = r.mutable_scan()->mutable_cartesian();
    c->set_timestamp_us(2'000'000'000'000'000 + k * 250'000LL);
    c->set_width(static_cast<uint32_t>(width));
    c->set_metres_per_pixel(mpp);
    c->set_encoding(v1::PIXEL_ENCODING_FLOAT32);
    c->set_pixels(std::string(reinterpret_cast<const char*>(image.data()), image.size() * sizeof(float)));
    drive.push_back(r);
  }
  std::vector<v1::LocalizeResponse> responses;
  ASSERT_TRUE(Stream(*server_, drive, &responses).ok());
  ASSERT_EQ(responses.size(), drive.size());
  EXPECT_FALSE(responses[0].estimate().has_radar_odometry()) << "nothing to register against";
  for (size_t k = 1; k < responses.size(); ++k) {
    ASSERT_TRUE(responses[k].estimate().has_radar_odometry()) << k;
    EXPECT_NEAR(responses[k].estimate().radar_odometry().distance_m(), 4.0, 0.5) << k;
    EXPECT_NEAR(responses[k].estimate().radar_odometry().yaw_change_rad(), 0.0, 0.02) << k;
  }
  // Odometry the vehicle sends is used as it is: the server estimates none.
  for (auto& r : drive) r.mutable_odometry()->set_distance_m(4.0);
  drive[0].mutable_odometry()->set_distance_m(0.0);
  responses.clear();
  ASSERT_TRUE(Stream(*server_, drive, &responses).ok());
  for (const auto& r : responses) EXPECT_FALSE(r.estimate().has_radar_odometry());
}

// A stream spliced from two distant parts of the route (the vehicle is "kidnapped"
// 140 m on) is re-found within 10 scans of the splice.
TEST_F(StreamSequenceTest, AKidnappedStreamIsReFound) {
  std::vector<v1::LocalizeRequest> drive;
  for (int k = 0; k < 30; ++k) drive.push_back(Drive("line", 20 + k, k));
  for (int k = 0; k < 30; ++k) drive.push_back(Drive("line", 120 + k, 30 + k));
  std::vector<v1::LocalizeResponse> responses;
  ASSERT_TRUE(Stream(*server_, drive, &responses).ok());
  ASSERT_EQ(responses.size(), drive.size());
  ASSERT_LE(std::fabs(responses[29].estimate().pose().x_m() - kSpacingM * 49), 10.0);
  int first_found = -1;
  for (int k = 30; k < 60; ++k) {
    const auto& e = responses[k].estimate();
    if (e.state() == v1::TRACK_STATE_TRACKING &&
        std::fabs(e.pose().x_m() - kSpacingM * (120 + k - 30)) <= 10.0) {
      first_found = k - 30;
      break;
    }
  }
  ASSERT_GE(first_found, 0) << "never re-found";
  EXPECT_LE(first_found, 10);
  // The belief needs evidence against the old place before it lets go: the two scans
  // right after the jump may still be accepted at the predicted old position (measured:
  // exactly those two). From the third on, nothing wrong is accepted.
  for (int k = 33; k < 60; ++k) {
    if (!responses[k].accepted()) continue;
    EXPECT_LE(std::fabs(responses[k].estimate().pose().x_m() - kSpacingM * (120 + k - 30)), 10.0)
        << k;
  }
}

// A stream that turns round mid-way (drives the line forward, then back) keeps being
// tracked through the turn, in the new direction.
TEST_F(StreamSequenceTest, TracksThroughAUTurn) {
  std::vector<v1::LocalizeRequest> drive;
  for (int k = 0; k < 30; ++k) drive.push_back(Drive("line", 50 + k, k));
  for (int k = 0; k < 30; ++k) drive.push_back(Drive("line", 79 - k, 30 + k));
  std::vector<v1::LocalizeResponse> responses;
  ASSERT_TRUE(Stream(*server_, drive, &responses).ok());
  ASSERT_EQ(responses.size(), drive.size());
  int tracked_after_turn = 0;
  for (size_t k = 40; k < responses.size(); ++k) {
    const double truth = kSpacingM * (79 - static_cast<int>(k - 30));
    const auto& e = responses[k].estimate();
    if (e.state() == v1::TRACK_STATE_TRACKING && std::fabs(e.pose().x_m() - truth) <= 10.0) {
      ++tracked_after_turn;
    }
  }
  EXPECT_GE(tracked_after_turn, 16) << "of the 20 scans from 10 after the turn";
  EXPECT_EQ(responses[29].estimate().direction(), v1::TRACK_DIRECTION_WITH);
  EXPECT_EQ(responses.back().estimate().direction(), v1::TRACK_DIRECTION_AGAINST);
}

TEST_F(StreamSequenceTest, BadOdometryAndAnotherRouteEndTheStreamNamingTheField) {
  ASSERT_TRUE(UploadLine(server_->map(), "other").ok());
  for (double bad : {std::nan(""), -1.0, 1e6}) {
    SCOPED_TRACE(bad);
    std::vector<v1::LocalizeRequest> drive;
    for (int k = 0; k < 6; ++k) drive.push_back(Drive("line", 40 + k, k));
    drive[4].mutable_odometry()->set_distance_m(bad);
    std::vector<v1::LocalizeResponse> responses;
    grpc::Status status = Stream(*server_, drive, &responses);
    EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << status.error_message();
    EXPECT_NE(status.error_message().find("requests[4]"), std::string::npos) << status.error_message();
    EXPECT_NE(status.error_message().find("odometry"), std::string::npos) << status.error_message();
    EXPECT_EQ(responses.size(), 4u);
  }
  std::vector<v1::LocalizeRequest> drive;
  for (int k = 0; k < 4; ++k) drive.push_back(Drive("line", 40 + k, k));
  drive[3].set_route_id("other");
  std::vector<v1::LocalizeResponse> responses;
  grpc::Status status = Stream(*server_, drive, &responses);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::FAILED_PRECONDITION) << status.error_message();
  EXPECT_NE(status.error_message().find("requests[3].route_id"), std::string::npos)
      << status.error_message();
  // Timestamps going backwards.
  drive[3] = Drive("line", 43, 1);
  responses.clear();
  status = Stream(*server_, drive, &responses);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << status.error_message();
  EXPECT_NE(status.error_message().find("timestamp"), std::string::npos) << status.error_message();
}

}  // namespace
}  // namespace radarplace::server::testing
