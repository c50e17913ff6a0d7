// Helpers for the radar tests: scratch folders and PNGs composed byte by byte, so the
// readers are checked against the dataset layout rather than against our own writer.
#pragma once

#include <stdlib.h>

#include <cstdint>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

namespace radarplace::radar::testing_util {

// A fresh folder under the test temp dir.
inline std::string MakeTempDir() {
  std::string pattern = ::testing::TempDir() + "/radar_test_XXXXXX";
  std::vector<char> buf(pattern.begin(), pattern.end());
  buf.push_back('\0');
  const char* dir = ::mkdtemp(buf.data());
  EXPECT_NE(dir, nullptr);
  return dir ? std::string(dir) : std::string();
}

// Writes rows × cols grey bytes as a PNG with OpenCV directly.
inline void WriteRawPng(const std::string& path, const std::vector<uint8_t>& bytes, int rows,
                        int cols) {
  ASSERT_EQ(bytes.size(), static_cast<size_t>(rows) * cols);
  const cv::Mat image(rows, cols, CV_8UC1, const_cast<uint8_t*>(bytes.data()));
  ASSERT_TRUE(cv::imwrite(path, image));
}

inline std::vector<uint8_t> ReadRawPng(const std::string& path, int* rows, int* cols) {
  const cv::Mat image = cv::imread(path, cv::IMREAD_UNCHANGED);
  *rows = image.rows;
  *cols = image.cols;
  std::vector<uint8_t> bytes;
  for (int r = 0; r < image.rows; ++r) {
    bytes.insert(bytes.end(), image.ptr<uint8_t>(r), image.ptr<uint8_t>(r) + image.cols);
  }
  return bytes;
}

}  // namespace radarplace::radar::testing_util
