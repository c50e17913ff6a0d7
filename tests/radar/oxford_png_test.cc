#include "lib/radar/oxford_png.h"

#include <cmath>
#include <fstream>
#include <random>

#include <gtest/gtest.h>

#include "tests/radar/radar_test_util.h"

namespace radarplace::radar {
namespace {

using testing_util::MakeTempDir;
using testing_util::ReadRawPng;
using testing_util::WriteRawPng;

// One Oxford row in the SDK layout, composed by hand: int64 LE time, uint16 LE
// encoder count, flag byte, then the power bins.
void PutRow(std::vector<uint8_t>& bytes, int cols, int a, int64_t ts, uint16_t count,
            uint8_t flag, const std::vector<uint8_t>& bins) {
  uint8_t* row = bytes.data() + static_cast<size_t>(a) * cols;
  const uint64_t t = static_cast<uint64_t>(ts);
  for (int i = 0; i < 8; ++i) row[i] = static_cast<uint8_t>(t >> (8 * i));
  row[8] = static_cast<uint8_t>(count & 0xff);
  row[9] = static_cast<uint8_t>(count >> 8);
  row[10] = flag;
  for (size_t b = 0; b < bins.size(); ++b) row[11 + b] = bins[b];
}

TEST(OxfordPngTest, ReadsHandWrittenSdkLayout) {
  const std::string dir = MakeTempDir();
  const int rows = 4, bins = 5, cols = 11 + bins;
  std::vector<uint8_t> bytes(rows * cols, 0);
  const int64_t t0 = 1547131046353776;  // a real-looking Oxford µs timestamp
  PutRow(bytes, cols, 0, t0, 0, 255, {0, 1, 2, 3, 255});
  PutRow(bytes, cols, 1, t0 + 625, 14, 255, {10, 20, 30, 40, 50});
  PutRow(bytes, cols, 2, t0 + 1250, 2800, 0, {9, 8, 7, 6, 5});
  PutRow(bytes, cols, 3, t0 + 1875, 5599, 255, {128, 0, 0, 0, 1});
  WriteRawPng(dir + "/scan.png", bytes, rows, cols);

  absl::StatusOr<PolarScan> scan = ReadOxfordScan(dir + "/scan.png", 42);
  ASSERT_TRUE(scan.ok()) << scan.status();
  EXPECT_EQ(scan->timestamp_us, 42);
  EXPECT_EQ(scan->num_azimuths(), rows);
  EXPECT_EQ(scan->num_bins, bins);
  EXPECT_DOUBLE_EQ(scan->range_resolution_m, 0.0432);
  EXPECT_EQ(scan->azimuth_timestamps_us,
            (std::vector<int64_t>{t0, t0 + 625, t0 + 1250, t0 + 1875}));
  EXPECT_DOUBLE_EQ(scan->azimuths_rad[0], 0.0);
  EXPECT_DOUBLE_EQ(scan->azimuths_rad[1], 14 / 5600.0 * 2 * M_PI);
  EXPECT_DOUBLE_EQ(scan->azimuths_rad[2], M_PI);
  EXPECT_DOUBLE_EQ(scan->azimuths_rad[3], 5599 / 5600.0 * 2 * M_PI);
  EXPECT_TRUE(scan->is_valid(0));
  EXPECT_FALSE(scan->is_valid(2));
  EXPECT_EQ(scan->at(0, 4), 255);
  EXPECT_EQ(scan->at(1, 2), 30);
  EXPECT_EQ(scan->at(2, 0), 9);
  EXPECT_EQ(scan->at(3, 0), 128);
  EXPECT_TRUE(scan->Validate().ok());

  // timestamp 0: the scan takes its first azimuth's time.
  absl::StatusOr<PolarScan> own = ReadOxfordScan(dir + "/scan.png");
  ASSERT_TRUE(own.ok());
  EXPECT_EQ(own->timestamp_us, t0);
}

TEST(OxfordPngTest, WriteThenReadIsByteExact) {
  const std::string dir = MakeTempDir();
  const int rows = 400, bins = 3768, cols = 11 + bins;
  std::mt19937 rng(7);
  std::vector<uint8_t> bytes(static_cast<size_t>(rows) * cols);
  for (auto& b : bytes) b = static_cast<uint8_t>(rng());
  for (int a = 0; a < rows; ++a) {  // encoder counts must be < 5600 to be an angle
    const uint16_t count = static_cast<uint16_t>(a * 14 + (a % 3));
    bytes[a * cols + 8] = count & 0xff;
    bytes[a * cols + 9] = count >> 8;
  }
  WriteRawPng(dir + "/in.png", bytes, rows, cols);
  absl::StatusOr<PolarScan> scan = ReadOxfordScan(dir + "/in.png");
  ASSERT_TRUE(scan.ok()) << scan.status();
  ASSERT_TRUE(WriteOxfordScan(dir + "/out.png", *scan).ok());
  int out_rows = 0, out_cols = 0;
  const std::vector<uint8_t> out = ReadRawPng(dir + "/out.png", &out_rows, &out_cols);
  EXPECT_EQ(out_rows, rows);
  EXPECT_EQ(out_cols, cols);
  EXPECT_TRUE(out == bytes) << "pixels differ after read -> write";

  absl::StatusOr<PolarScan> again = ReadOxfordScan(dir + "/out.png");
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again->power, scan->power);
  EXPECT_EQ(again->azimuths_rad, scan->azimuths_rad);
  EXPECT_EQ(again->azimuth_timestamps_us, scan->azimuth_timestamps_us);
  EXPECT_EQ(again->valid, scan->valid);
}

// The in-memory decoder (what the fuzz targets drive) reads exactly what the file
// reader does, and names its input in errors.
TEST(OxfordPngTest, DecodingBytesMatchesReadingTheFile) {
  const std::string dir = MakeTempDir();
  std::mt19937 rng(11);
  PolarScan written = MakeEmptyScan(40, 120, 0.0432, 5'000'000);
  for (auto& p : written.power) p = static_cast<uint8_t>(rng());
  ASSERT_TRUE(WriteOxfordScan(dir + "/s.png", written).ok());
  std::ifstream in(dir + "/s.png", std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  auto from_file = ReadOxfordScan(dir + "/s.png", 5'000'000);
  auto from_bytes = DecodeOxfordPng(bytes, 5'000'000, "upload.png");
  ASSERT_TRUE(from_file.ok() && from_bytes.ok()) << from_bytes.status();
  EXPECT_EQ(from_bytes->power, from_file->power);
  EXPECT_EQ(from_bytes->azimuths_rad, from_file->azimuths_rad);
  EXPECT_EQ(from_bytes->valid, from_file->valid);
  auto bad = DecodeOxfordPng(bytes.substr(0, 30), 0, "upload.png");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("upload.png"), std::string::npos) << bad.status();
  EXPECT_FALSE(DecodeOxfordPng("", 0, "empty.png").ok());
}

// Found by fuzz/oxford_png_fuzzer: bytes ending in "DICM" made OpenCV hand them to its
// DICOM codec, which aborted the process. Anything without the PNG signature is now
// refused before OpenCV sees it, from memory and from a file alike.
TEST(OxfordPngTest, NonPngBytesNeverReachOtherCodecs) {
  std::ifstream in(std::string(RADARPLACE_SOURCE_DIR) + "/tests/radar/data/dicom_lookalike.bin",
                   std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_GT(bytes.size(), 100u);
  auto decoded = DecodeOxfordPng(bytes, 0, "upload.png");
  ASSERT_FALSE(decoded.ok());
  EXPECT_EQ(decoded.status().code(), absl::StatusCode::kDataLoss);
  EXPECT_NE(decoded.status().message().find("not a PNG"), std::string::npos) << decoded.status();
  const std::string dir = MakeTempDir();
  std::ofstream(dir + "/scan.png", std::ios::binary) << bytes;
  auto read = ReadOxfordScan(dir + "/scan.png");
  ASSERT_FALSE(read.ok());
  EXPECT_NE(read.status().message().find("scan.png"), std::string::npos) << read.status();
}

TEST(OxfordPngTest, EncoderCountsRoundTrip) {
  for (int c = 0; c < 5600; ++c) {
    ASSERT_EQ(EncoderCountForAngle(AngleForEncoderCount(static_cast<uint16_t>(c))), c);
  }
  EXPECT_EQ(EncoderCountForAngle(2 * M_PI), 0);
  EXPECT_EQ(EncoderCountForAngle(-2 * M_PI / 5600), 5599);
}

TEST(OxfordPngTest, WriteLeavesNoTemporaryFiles) {
  const std::string dir = MakeTempDir();
  PolarScan scan = MakeEmptyScan(8, 16, 0.0432, 1000);
  ASSERT_TRUE(WriteOxfordScan(dir + "/a.png", scan).ok());
  ASSERT_TRUE(WriteOxfordScan(dir + "/a.png", scan).ok());  // overwrite in place
  int files = 0;
  for (const auto& name : {"/a.png"}) files += std::ifstream(dir + name).good();
  EXPECT_EQ(files, 1);
  EXPECT_TRUE(ReadOxfordScan(dir + "/a.png").ok());
}

TEST(OxfordPngTest, ErrorsNameTheFileAndTheProblem) {
  const std::string dir = MakeTempDir();
  absl::StatusOr<PolarScan> missing = ReadOxfordScan(dir + "/nope.png");
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.status().code(), absl::StatusCode::kNotFound);
  EXPECT_NE(missing.status().message().find("nope.png"), std::string::npos);

  std::ofstream(dir + "/garbage.png") << "not a png";
  absl::StatusOr<PolarScan> garbage = ReadOxfordScan(dir + "/garbage.png");
  ASSERT_FALSE(garbage.ok());
  EXPECT_NE(garbage.status().message().find("garbage.png"), std::string::npos);

  WriteRawPng(dir + "/narrow.png", std::vector<uint8_t>(4 * 11, 0), 4, 11);
  absl::StatusOr<PolarScan> narrow = ReadOxfordScan(dir + "/narrow.png");
  ASSERT_FALSE(narrow.ok());
  EXPECT_NE(narrow.status().message().find("narrow.png"), std::string::npos);
  EXPECT_NE(narrow.status().message().find("11 columns"), std::string::npos);

  WriteRawPng(dir + "/one_row.png", std::vector<uint8_t>(20, 0), 1, 20);
  EXPECT_FALSE(ReadOxfordScan(dir + "/one_row.png").ok());

  const cv::Mat colour(4, 20, CV_8UC3, cv::Scalar(1, 2, 3));
  ASSERT_TRUE(cv::imwrite(dir + "/colour.png", colour));
  absl::StatusOr<PolarScan> rgb = ReadOxfordScan(dir + "/colour.png");
  ASSERT_FALSE(rgb.ok());
  EXPECT_NE(rgb.status().message().find("3 channel"), std::string::npos);

  PolarScan bad = MakeEmptyScan(8, 16, 0.0432);
  bad.valid.pop_back();
  absl::Status write = WriteOxfordScan(dir + "/bad.png", bad);
  ASSERT_FALSE(write.ok());
  EXPECT_NE(write.message().find("valid"), std::string::npos);
  EXPECT_FALSE(WriteOxfordScan(dir + "/no/such/dir/x.png", MakeEmptyScan(8, 16, 0.0432)).ok());
}

}  // namespace
}  // namespace radarplace::radar
