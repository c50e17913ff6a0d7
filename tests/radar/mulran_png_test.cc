#include "lib/radar/mulran_png.h"

#include <gtest/gtest.h>

#include "tests/radar/radar_test_util.h"

namespace radarplace::radar {
namespace {

using testing_util::MakeTempDir;
using testing_util::WriteRawPng;

TEST(MulRanPngTest, ReadsTransposedLayout) {
  const std::string dir = MakeTempDir();
  const int bins = 7, azimuths = 5;  // image: rows = range bins, columns = azimuths
  std::vector<uint8_t> bytes(bins * azimuths);
  for (int b = 0; b < bins; ++b)
    for (int a = 0; a < azimuths; ++a) bytes[b * azimuths + a] = static_cast<uint8_t>(10 * a + b);
  WriteRawPng(dir + "/1566279863519346528.png", bytes, bins, azimuths);
  absl::StatusOr<PolarScan> scan = ReadMulRanScan(dir + "/1566279863519346528.png", 1566279863519346);
  ASSERT_TRUE(scan.ok()) << scan.status();
  EXPECT_EQ(scan->num_azimuths(), azimuths);
  EXPECT_EQ(scan->num_bins, bins);
  EXPECT_DOUBLE_EQ(scan->range_resolution_m, 200.0 / 3360);
  EXPECT_EQ(scan->timestamp_us, 1566279863519346);
  for (int a = 0; a < azimuths; ++a) {
    EXPECT_DOUBLE_EQ(scan->azimuths_rad[a], 2 * M_PI * a / azimuths);
    EXPECT_TRUE(scan->is_valid(a));
    EXPECT_EQ(scan->azimuth_timestamps_us[a], 1566279863519346);
    for (int b = 0; b < bins; ++b) EXPECT_EQ(scan->at(a, b), 10 * a + b) << a << "," << b;
  }
  EXPECT_TRUE(scan->Validate().ok());
}

TEST(MulRanPngTest, Errors) {
  const std::string dir = MakeTempDir();
  absl::StatusOr<PolarScan> missing = ReadMulRanScan(dir + "/1.png", 0);
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.status().message().find("1.png"), std::string::npos);
  WriteRawPng(dir + "/2.png", std::vector<uint8_t>(10, 0), 10, 1);
  absl::StatusOr<PolarScan> one_column = ReadMulRanScan(dir + "/2.png", 0);
  ASSERT_FALSE(one_column.ok());
  EXPECT_NE(one_column.status().message().find("2.png"), std::string::npos);
  EXPECT_NE(one_column.status().message().find("10 x 1"), std::string::npos);
}

}  // namespace
}  // namespace radarplace::radar
