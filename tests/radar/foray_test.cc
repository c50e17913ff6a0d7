#include "lib/radar/foray.h"

#include <sys/stat.h>

#include <cmath>
#include <fstream>

#include <gtest/gtest.h>

#include "lib/radar/oxford_png.h"
#include "tests/radar/radar_test_util.h"

namespace radarplace::radar {
namespace {

using testing_util::MakeTempDir;
using testing_util::WriteRawPng;

void MakeDir(const std::string& path) { ::mkdir(path.c_str(), 0755); }

// A three-scan Oxford foray, 0.25 s apart, driving north 1 m per 0.25 s.
std::string MakeOxfordForay(bool with_ins = true) {
  const std::string dir = MakeTempDir();
  MakeDir(dir + "/radar");
  MakeDir(dir + "/gps");
  std::ofstream index(dir + "/radar.timestamps");
  for (int k = 0; k < 3; ++k) {
    const int64_t ts = 1000000 + k * 250000;
    index << ts << " 1\n";
    PolarScan scan = MakeEmptyScan(8, 20, kOxfordRangeResolutionM, ts);
    scan.row(0)[k] = 200;
    EXPECT_TRUE(WriteOxfordScan(dir + "/radar/" + std::to_string(ts) + ".png", scan).ok());
  }
  if (with_ins) {
    std::ofstream ins(dir + "/gps/ins.csv");
    ins << "timestamp,ins_status,latitude,longitude,altitude,northing,easting,down,utm_zone,"
           "velocity_north,velocity_east,velocity_down,roll,pitch,yaw\n";
    ins << "900000,INS_SOLUTION_GOOD,0,0,0,99.6,50,0,30U,0,0,0,0,0,3.0\n";
    ins << "1600000,INS_SOLUTION_GOOD,0,0,0,102.4,50,0,30U,0,0,0,0,0,-3.0\n";
  }
  return dir;
}

TEST(ForayTest, OpensOxfordForayWithGroundTruth) {
  const std::string dir = MakeOxfordForay();
  absl::StatusOr<Foray> foray = Foray::Open(dir + "/");
  ASSERT_TRUE(foray.ok()) << foray.status();
  EXPECT_EQ(foray->format(), ForayFormat::kOxford);
  EXPECT_STREQ(ForayFormatName(foray->format()), "oxford");
  EXPECT_EQ(foray->size(), 3u);
  EXPECT_EQ(foray->timestamps_us(), (std::vector<int64_t>{1000000, 1250000, 1500000}));
  EXPECT_DOUBLE_EQ(foray->duration_s(), 0.5);
  EXPECT_DOUBLE_EQ(foray->range_resolution_m(), 0.0432);
  ASSERT_TRUE(foray->has_ground_truth());
  ASSERT_EQ(foray->poses().size(), 3u);
  EXPECT_NEAR(foray->poses()[0].x, 100.0, 1e-9);  // 99.6 + 0.1/0.7·2.8
  EXPECT_NEAR(foray->poses()[2].x, 102.0, 1e-9);
  EXPECT_NEAR(foray->distance_driven_m(), 2.0, 1e-9);
  EXPECT_GT(std::abs(foray->poses()[1].yaw), 3.0);  // 3.0 → −3.0 passes through π
  for (size_t k = 0; k < 3; ++k) {
    absl::StatusOr<PolarScan> scan = foray->ReadScan(k);
    ASSERT_TRUE(scan.ok()) << scan.status();
    EXPECT_EQ(scan->timestamp_us, foray->timestamps_us()[k]);
    EXPECT_EQ(scan->at(0, static_cast<int>(k)), 200);
  }
  absl::StatusOr<PolarScan> beyond = foray->ReadScan(3);
  ASSERT_FALSE(beyond.ok());
  EXPECT_EQ(beyond.status().code(), absl::StatusCode::kOutOfRange);
}

TEST(ForayTest, OxfordWithoutGroundTruth) {
  absl::StatusOr<Foray> foray = Foray::Open(MakeOxfordForay(false));
  ASSERT_TRUE(foray.ok()) << foray.status();
  EXPECT_FALSE(foray->has_ground_truth());
  EXPECT_EQ(foray->distance_driven_m(), 0.0);
}

TEST(ForayTest, OpensMulRanForayAtEachLevel) {
  const std::string root = MakeTempDir();
  MakeDir(root + "/sensor_data");
  MakeDir(root + "/sensor_data/radar");
  MakeDir(root + "/sensor_data/radar/polar");
  const int64_t t0 = 1566279863519346528;
  for (int k = 0; k < 2; ++k) {
    std::vector<uint8_t> bytes(30 * 4, static_cast<uint8_t>(k + 1));
    WriteRawPng(root + "/sensor_data/radar/polar/" + std::to_string(t0 + k * 250000000) + ".png",
                bytes, 30, 4);
  }
  std::ofstream(root + "/global_pose.csv")
      << t0 << ",1,0,0,0,0,1,0,0,0,0,1,0\n"
      << t0 + 250000000 << ",1,0,0,3,0,1,0,4,0,0,1,0\n";
  for (const std::string& dir :
       {root, root + "/sensor_data", root + "/sensor_data/radar"}) {
    absl::StatusOr<Foray> foray = Foray::Open(dir);
    ASSERT_TRUE(foray.ok()) << dir << ": " << foray.status();
    EXPECT_EQ(foray->format(), ForayFormat::kMulRan);
    EXPECT_EQ(foray->size(), 2u);
    EXPECT_EQ(foray->timestamps_us()[0], t0 / 1000);
    EXPECT_DOUBLE_EQ(foray->range_resolution_m(), 200.0 / 3360);
    ASSERT_TRUE(foray->has_ground_truth()) << dir;
    EXPECT_NEAR(foray->distance_driven_m(), 5.0, 1e-9);
    absl::StatusOr<PolarScan> scan = foray->ReadScan(1);
    ASSERT_TRUE(scan.ok()) << scan.status();
    EXPECT_EQ(scan->num_azimuths(), 4);
    EXPECT_EQ(scan->num_bins, 30);
    EXPECT_EQ(scan->at(3, 29), 2);
  }
}

std::string OpenError(const std::string& dir) {
  absl::StatusOr<Foray> foray = Foray::Open(dir);
  EXPECT_FALSE(foray.ok()) << dir;
  return foray.ok() ? std::string() : std::string(foray.status().message());
}

TEST(ForayTest, ErrorsNameFileAndLine) {
  EXPECT_NE(OpenError("/no/such/foray").find("/no/such/foray"), std::string::npos);

  const std::string empty_dir = MakeTempDir();
  EXPECT_NE(OpenError(empty_dir).find("not a recognised foray"), std::string::npos);

  const std::string empty_index = MakeTempDir();
  std::ofstream(empty_index + "/radar.timestamps") << "\n";
  EXPECT_NE(OpenError(empty_index).find("empty foray"), std::string::npos);

  const std::string backwards = MakeOxfordForay();
  std::ofstream(backwards + "/radar.timestamps") << "1000000 1\n1500000 1\n1250000 1\n";
  const std::string back_msg = OpenError(backwards);
  EXPECT_NE(back_msg.find("radar.timestamps:3"), std::string::npos) << back_msg;
  EXPECT_NE(back_msg.find("does not increase"), std::string::npos) << back_msg;

  const std::string malformed = MakeOxfordForay();
  std::ofstream(malformed + "/radar.timestamps") << "1000000 1\nhello 1\n";
  const std::string bad_msg = OpenError(malformed);
  EXPECT_NE(bad_msg.find("radar.timestamps:2"), std::string::npos) << bad_msg;

  const std::string missing_scan = MakeOxfordForay();
  std::ofstream(missing_scan + "/radar.timestamps", std::ios::app) << "1750000 1\n";
  const std::string missing_msg = OpenError(missing_scan);
  EXPECT_NE(missing_msg.find("1750000.png"), std::string::npos) << missing_msg;
  EXPECT_NE(missing_msg.find("entry 4"), std::string::npos) << missing_msg;

  const std::string bad_ins = MakeOxfordForay();
  std::ofstream(bad_ins + "/gps/ins.csv", std::ios::app) << "1700000,X,0,0,0,oops,0,0,30U,0,0,0,0,0,0\n";
  const std::string ins_msg = OpenError(bad_ins);
  EXPECT_NE(ins_msg.find("ins.csv:4"), std::string::npos) << ins_msg;

  const std::string mulran = MakeTempDir();
  MakeDir(mulran + "/polar");
  EXPECT_NE(OpenError(mulran).find("empty foray"), std::string::npos);
  std::ofstream(mulran + "/polar/not_a_time.png") << "x";
  EXPECT_NE(OpenError(mulran).find("not_a_time.png"), std::string::npos);

  // A scan that exists in the index but does not decode fails on read, naming it.
  const std::string corrupt = MakeOxfordForay(false);
  std::ofstream(corrupt + "/radar/1250000.png") << "truncated";
  absl::StatusOr<Foray> foray = Foray::Open(corrupt);
  ASSERT_TRUE(foray.ok());
  absl::StatusOr<PolarScan> scan = foray->ReadScan(1);
  ASSERT_FALSE(scan.ok());
  EXPECT_NE(scan.status().message().find("1250000.png"), std::string::npos);
}

}  // namespace
}  // namespace radarplace::radar
