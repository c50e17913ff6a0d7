#include "server/scan_decoder.h"

#include <gtest/gtest.h>

#include "tests/server/test_support.h"

namespace radarplace::server {
namespace {

TEST(ScanDecoderTest, PolarMatchesTheConverterAndCachesTablesPerGeometry) {
  ScanDecoder decoder(64, 2.0);
  v1::Scan scan = testing::MakeScan(3, 1);
  std::vector<float> image(64 * 64);
  ASSERT_TRUE(decoder.Decode(scan, "scan", image.data()).ok());
  radar::PolarToCartesian converter({64, 2.0}, testing::kTestAzimuths, testing::kTestBins,
                                    testing::kTestResolution);
  std::vector<float> expected(64 * 64);
  converter.Convert(reinterpret_cast<const uint8_t*>(scan.polar().power().data()), testing::kTestBins,
                    expected.data());
  EXPECT_EQ(image, expected);
  ASSERT_TRUE(decoder.Decode(testing::MakeScan(4, 2), "scan", image.data()).ok());
  EXPECT_EQ(decoder.cached_tables(), 1u);  // same geometry, one table

  // Explicit, rotated azimuths are another geometry.
  v1::Scan rotated = scan;
  for (int a = 0; a < testing::kTestAzimuths; ++a) {
    rotated.mutable_polar()->add_azimuths_rad(0.01 + 6.283185307179586 * a / testing::kTestAzimuths);
  }
  ASSERT_TRUE(decoder.Decode(rotated, "scan", image.data()).ok());
  EXPECT_EQ(decoder.cached_tables(), 2u);
  EXPECT_NE(image, expected);
}

TEST(ScanDecoderTest, CroppedScansGiveTheSameImage) {
  ScanDecoder decoder(64, 2.0);
  const int needed = decoder.BinsNeeded(testing::kTestResolution);
  ASSERT_LT(needed, 400);
  // A 400-bin scan and its crop to the bins the model reads.
  v1::Scan full;
  v1::PolarScan* p = full.mutable_polar();
  p->set_num_azimuths(64);
  p->set_num_bins(400);
  p->set_range_resolution_m(0.5);
  std::string power(64 * 400, '\0');
  for (size_t i = 0; i < power.size(); ++i) power[i] = static_cast<char>((i * 37) % 251);
  p->set_power(power);
  v1::Scan cropped = full;
  std::string crop;
  for (int a = 0; a < 64; ++a) crop += power.substr(a * 400, needed);
  cropped.mutable_polar()->set_num_bins(needed);
  cropped.mutable_polar()->set_power(crop);
  std::vector<float> a(64 * 64), b(64 * 64);
  ASSERT_TRUE(decoder.Decode(full, "s", a.data()).ok());
  ASSERT_TRUE(decoder.Decode(cropped, "s", b.data()).ok());
  EXPECT_EQ(a, b);
  EXPECT_EQ(decoder.cached_tables(), 1u);
}

TEST(ScanDecoderTest, CartesianUint8AndFloat) {
  ScanDecoder decoder(64, 2.0);
  v1::Scan scan;
  v1::CartesianImage* c = scan.mutable_cartesian();
  c->set_width(64);
  c->set_metres_per_pixel(2.0);
  c->set_timestamp_us(42);
  c->set_pixels(std::string(64 * 64, '\xff'));
  std::vector<float> image(64 * 64);
  ASSERT_TRUE(decoder.Decode(scan, "s", image.data()).ok());
  EXPECT_FLOAT_EQ(image[100], 1.0f);
  EXPECT_EQ(ScanDecoder::Timestamp(scan), 42);
  std::vector<float> floats(64 * 64, 0.25f);
  c->set_encoding(v1::PIXEL_ENCODING_FLOAT32);
  c->set_pixels(std::string(reinterpret_cast<const char*>(floats.data()), floats.size() * 4));
  ASSERT_TRUE(decoder.Decode(scan, "s", image.data()).ok());
  EXPECT_EQ(image, floats);
  floats[3] = 1.5f;
  c->set_pixels(std::string(reinterpret_cast<const char*>(floats.data()), floats.size() * 4));
  EXPECT_EQ(decoder.Decode(scan, "s", image.data()).code(), absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace radarplace::server
