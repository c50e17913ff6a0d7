#include "lib/radar/ground_truth.h"

#include <cmath>
#include <fstream>

#include <gtest/gtest.h>

#include "tests/radar/radar_test_util.h"

namespace radarplace::radar {
namespace {

using testing_util::MakeTempDir;

constexpr char kInsHeader[] =
    "timestamp,ins_status,latitude,longitude,altitude,northing,easting,down,utm_zone,"
    "velocity_north,velocity_east,velocity_down,roll,pitch,yaw\n";

std::string InsRow(int64_t ts, double northing, double easting, double yaw) {
  std::ostringstream row;
  row.precision(17);
  row << ts << ",INS_SOLUTION_GOOD,51.76,-1.26,110.0," << northing << "," << easting
      << ",-110.0,30U,0.1,0.2,0.0,0.01,0.02," << yaw << "\n";
  return row.str();
}

std::string WriteFile(const std::string& path, const std::string& text) {
  std::ofstream(path) << text;
  return path;
}

TEST(GroundTruthTest, WrapAngleIsHalfOpenAtMinusPi) {
  EXPECT_DOUBLE_EQ(WrapAngle(M_PI), M_PI);
  EXPECT_DOUBLE_EQ(WrapAngle(-M_PI), M_PI);
  EXPECT_NEAR(WrapAngle(3 * M_PI / 2), -M_PI / 2, 1e-12);
  EXPECT_NEAR(WrapAngle(-7.0), -7.0 + 2 * M_PI, 1e-12);
  EXPECT_DOUBLE_EQ(WrapAngle(0.25), 0.25);
}

TEST(GroundTruthTest, ReadsOxfordInsByColumnName) {
  const std::string dir = MakeTempDir();
  const std::string path = WriteFile(dir + "/ins.csv", std::string(kInsHeader) +
                                                           InsRow(1000, 5735000.5, 620000.25, 0.5) +
                                                           InsRow(2000, 5735010.5, 620001.25, -0.5));
  absl::StatusOr<std::vector<TimedPose>> track = ReadOxfordIns(path);
  ASSERT_TRUE(track.ok()) << track.status();
  ASSERT_EQ(track->size(), 2u);
  EXPECT_EQ((*track)[0].timestamp_us, 1000);
  EXPECT_DOUBLE_EQ((*track)[0].pose.x, 5735000.5);
  EXPECT_DOUBLE_EQ((*track)[0].pose.y, 620000.25);
  EXPECT_DOUBLE_EQ((*track)[1].pose.yaw, -0.5);

  // Columns are found by name, not position.
  const std::string swapped = WriteFile(dir + "/swapped.csv",
                                        "yaw,easting,timestamp,northing\n0.1,2.0,10,1.0\n");
  absl::StatusOr<std::vector<TimedPose>> other = ReadOxfordIns(swapped);
  ASSERT_TRUE(other.ok()) << other.status();
  EXPECT_EQ((*other)[0].timestamp_us, 10);
  EXPECT_DOUBLE_EQ((*other)[0].pose.x, 1.0);
  EXPECT_DOUBLE_EQ((*other)[0].pose.y, 2.0);
  EXPECT_DOUBLE_EQ((*other)[0].pose.yaw, 0.1);
}

TEST(GroundTruthTest, InterpolatesPositionAndYawAcrossTheWrap) {
  std::vector<TimedPose> track = {{0, {0, 0, M_PI - 0.1}}, {100, {10, -20, -M_PI + 0.1}},
                                  {200, {10, -20, -M_PI + 0.1}}};
  const Pose2D mid = InterpolatePose(track, 50);
  EXPECT_DOUBLE_EQ(mid.x, 5);
  EXPECT_DOUBLE_EQ(mid.y, -10);
  EXPECT_NEAR(std::abs(mid.yaw), M_PI, 1e-12);  // through 180°, not through 0
  const Pose2D quarter = InterpolatePose(track, 25);
  EXPECT_NEAR(quarter.yaw, M_PI - 0.05, 1e-12);
  const Pose2D three_quarters = InterpolatePose(track, 75);
  EXPECT_NEAR(three_quarters.yaw, -M_PI + 0.05, 1e-12);
  // Clamped outside the track.
  EXPECT_DOUBLE_EQ(InterpolatePose(track, -5).x, 0);
  EXPECT_DOUBLE_EQ(InterpolatePose(track, 999).y, -20);
  // Exactly on a sample.
  EXPECT_DOUBLE_EQ(InterpolatePose(track, 100).x, 10);
}

TEST(GroundTruthTest, ReadsMulRanGlobalPose) {
  const std::string dir = MakeTempDir();
  const double c = std::cos(2.0), s = std::sin(2.0);
  std::ostringstream text;
  text.precision(17);
  text << "1566279863519346528," << c << "," << -s << ",0,353.5," << s << "," << c
       << ",0,-12.25,0,0,1,3.0\n";
  text << "1566279863619346528, 1,0,0,354.5, 0,1,0,-12.25, 0,0,1,3.0\n";
  const std::string path = WriteFile(dir + "/global_pose.csv", text.str());
  absl::StatusOr<std::vector<TimedPose>> track = ReadMulRanGlobalPose(path);
  ASSERT_TRUE(track.ok()) << track.status();
  ASSERT_EQ(track->size(), 2u);
  EXPECT_EQ((*track)[0].timestamp_us, 1566279863519346);
  EXPECT_DOUBLE_EQ((*track)[0].pose.x, 353.5);
  EXPECT_DOUBLE_EQ((*track)[0].pose.y, -12.25);
  EXPECT_NEAR((*track)[0].pose.yaw, 2.0, 1e-12);
  EXPECT_DOUBLE_EQ((*track)[1].pose.yaw, 0.0);
}

TEST(GroundTruthTest, ErrorsNameFileLineAndField) {
  const std::string dir = MakeTempDir();
  auto message = [](const absl::StatusOr<std::vector<TimedPose>>& r) {
    EXPECT_FALSE(r.ok());
    return std::string(r.status().message());
  };
  EXPECT_NE(message(ReadOxfordIns(dir + "/missing.csv")).find("missing.csv"), std::string::npos);

  const std::string no_yaw = WriteFile(dir + "/no_yaw.csv", "timestamp,northing,easting\n1,2,3\n");
  EXPECT_NE(message(ReadOxfordIns(no_yaw)).find("no 'yaw' column"), std::string::npos);

  const std::string bad_number = WriteFile(
      dir + "/bad.csv", std::string(kInsHeader) + InsRow(1, 2, 3, 0) +
                            "2,INS_SOLUTION_GOOD,0,0,0,abc,1,0,30U,0,0,0,0,0,0\n");
  const std::string bad = message(ReadOxfordIns(bad_number));
  EXPECT_NE(bad.find("bad.csv:3"), std::string::npos) << bad;
  EXPECT_NE(bad.find("northing"), std::string::npos) << bad;
  EXPECT_NE(bad.find("abc"), std::string::npos) << bad;

  const std::string short_row =
      WriteFile(dir + "/short.csv", std::string(kInsHeader) + "5,INS_SOLUTION_GOOD,1\n");
  const std::string short_msg = message(ReadOxfordIns(short_row));
  EXPECT_NE(short_msg.find("short.csv:2"), std::string::npos) << short_msg;
  EXPECT_NE(short_msg.find("expected 15"), std::string::npos) << short_msg;

  const std::string backwards = WriteFile(dir + "/backwards.csv", std::string(kInsHeader) +
                                                                      InsRow(10, 0, 0, 0) +
                                                                      InsRow(10, 1, 1, 0));
  const std::string back_msg = message(ReadOxfordIns(backwards));
  EXPECT_NE(back_msg.find("backwards.csv:3"), std::string::npos) << back_msg;
  EXPECT_NE(back_msg.find("does not increase"), std::string::npos) << back_msg;

  const std::string header_only = WriteFile(dir + "/header_only.csv", kInsHeader);
  EXPECT_NE(message(ReadOxfordIns(header_only)).find("no INS rows"), std::string::npos);

  const std::string mulran_short = WriteFile(dir + "/gp.csv", "1,2,3\n");
  const std::string gp = message(ReadMulRanGlobalPose(mulran_short));
  EXPECT_NE(gp.find("gp.csv:1"), std::string::npos) << gp;
  EXPECT_NE(gp.find("expected 13"), std::string::npos) << gp;
  const std::string mulran_nan =
      WriteFile(dir + "/gp2.csv", "1,1,0,0,0,0,1,0,0,0,0,1,0\n2,1,0,0,x,0,1,0,0,0,0,1,0\n");
  EXPECT_NE(message(ReadMulRanGlobalPose(mulran_nan)).find("gp2.csv:2"), std::string::npos);
}

}  // namespace
}  // namespace radarplace::radar
