// The atomic PNG writer every figure and scan goes through.
#include "lib/radar/png_file.h"

#include <filesystem>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "tests/radar/radar_test_util.h"

namespace radarplace::radar {
namespace {

TEST(PngFileTest, ColourImagesRoundTripAndLeaveNoTemporaryFiles) {
  const std::string dir = testing_util::MakeTempDir();
  cv::Mat image(30, 40, CV_8UC3);
  cv::randu(image, cv::Scalar::all(0), cv::Scalar::all(255));
  const std::string path = dir + "/figure.png";
  ASSERT_TRUE(WritePng(path, image).ok());
  ASSERT_TRUE(WritePng(path, image).ok());  // overwriting is fine
  const cv::Mat back = cv::imread(path, cv::IMREAD_UNCHANGED);
  ASSERT_EQ(back.type(), CV_8UC3);
  EXPECT_EQ(cv::norm(image, back, cv::NORM_INF), 0.0);
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    ++files;
    EXPECT_EQ(entry.path().filename(), "figure.png");
  }
  EXPECT_EQ(files, 1);
}

TEST(PngFileTest, ErrorsNameThePath) {
  const cv::Mat image(4, 4, CV_8UC1, cv::Scalar(7));
  const auto missing_dir = WritePng("/nonexistent-radarplace-dir/x.png", image);
  EXPECT_FALSE(missing_dir.ok());
  EXPECT_NE(missing_dir.message().find("/nonexistent-radarplace-dir/x.png"), std::string::npos);
  const cv::Mat empty;
  const std::string dir = testing_util::MakeTempDir();
  const auto bad_image = WritePng(dir + "/empty.png", empty);
  EXPECT_FALSE(bad_image.ok());
  EXPECT_NE(bad_image.message().find("empty.png"), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(dir + "/empty.png"));
}

}  // namespace
}  // namespace radarplace::radar
