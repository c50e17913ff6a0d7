#include "lib/radar/preview.h"

#include <gtest/gtest.h>

#include "tests/radar/radar_test_util.h"

namespace radarplace::radar {
namespace {

TEST(PreviewTest, PolarAndCartesianPanelsSideBySide) {
  PolarScan scan = MakeEmptyScan(400, 300, 0.2);
  // A bright wedge straight ahead, ±3 azimuths (±2.7°) around θ = 0.
  for (int a : {397, 398, 399, 0, 1, 2, 3})
    for (int b = 0; b < 300; ++b) scan.row(a)[b] = 255;
  absl::StatusOr<PreviewImage> image = RenderScanPreview(scan, CartesianGeometry{64, 1.0});
  ASSERT_TRUE(image.ok()) << image.status();
  EXPECT_EQ(image->rows, 64);
  EXPECT_EQ(image->cols, 2 * 64 + 2);
  auto px = [&](int r, int c) { return image->pixels[r * image->cols + c]; };
  EXPECT_EQ(px(10, 64), 255);  // the rule
  EXPECT_GT(px(0, 20), 0);     // polar panel, azimuth row 0 is bright
  EXPECT_EQ(px(40, 20), 0);
  // Cartesian panel: bright straight up from the centre (column 31/32), dark below.
  const int left = 64 + 2;
  EXPECT_GT(std::max(px(5, left + 31), px(5, left + 32)), 100);
  EXPECT_EQ(px(60, left + 31), 0);

  const std::string dir = testing_util::MakeTempDir();
  ASSERT_TRUE(WriteScanPreview(scan, CartesianGeometry{64, 1.0}, dir + "/p.png").ok());
  int rows = 0, cols = 0;
  EXPECT_EQ(testing_util::ReadRawPng(dir + "/p.png", &rows, &cols), image->pixels);

  PolarScan bad = scan;
  bad.power.pop_back();
  EXPECT_FALSE(RenderScanPreview(bad, CartesianGeometry{64, 1.0}).ok());
}

}  // namespace
}  // namespace radarplace::radar
