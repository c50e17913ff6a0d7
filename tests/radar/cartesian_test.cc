#include "lib/radar/cartesian.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <thread>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace radarplace::radar {
namespace {

// The SDK's formula in double precision with plain bilinear interpolation (no 1/32
// quantisation): our output must agree with it to within the quantisation error.
float ReferencePixel(const PolarScan& scan, const CartesianGeometry& g, int i, int j) {
  const double m = g.HalfExtentM();
  const int w = g.width;
  auto coord = [&](int k) { return w == 1 ? 0.0 : -m + k * 2.0 * m / (w - 1); };
  const double x = -coord(i), y = coord(j);
  const double r = std::hypot(x, y);
  double theta = std::atan2(y, x);
  if (theta < 0) theta += 2 * M_PI;
  const double res = scan.range_resolution_m;
  const double u = std::max(0.0, (r - res / 2) / res);
  const double step = scan.azimuths_rad[1] - scan.azimuths_rad[0];
  const double v = (theta - scan.azimuths_rad[0]) / step + 1;
  const int a = scan.num_azimuths();
  auto sample = [&](int padded_row, int col) -> double {
    if (padded_row < 0 || padded_row > a + 1 || col < 0 || col >= scan.num_bins) return 0;
    const int row = padded_row == 0 ? a - 1 : (padded_row == a + 1 ? 0 : padded_row - 1);
    return scan.at(row, col) / 255.0;
  };
  const int u0 = static_cast<int>(std::floor(u)), v0 = static_cast<int>(std::floor(v));
  const double fu = u - u0, fv = v - v0;
  return static_cast<float>((1 - fv) * ((1 - fu) * sample(v0, u0) + fu * sample(v0, u0 + 1)) +
                            fv * ((1 - fu) * sample(v0 + 1, u0) + fu * sample(v0 + 1, u0 + 1)));
}

TEST(CartesianTest, BrightBinLandsOnTheSdkPixelOddWidth) {
  // W = 5, 1 m/px: pixel coordinates −2..2, sensor at the centre pixel (2, 2).
  // res 0.8 m: the pixel 2 m ahead has u = (2 − 0.4)/0.8 = 2, i.e. exactly bin 2.
  CartesianGeometry g{5, 1.0};
  PolarScan scan = MakeEmptyScan(4, 8, 0.8);
  scan.row(0)[2] = 255;  // θ = 0: ahead → row 0, column 2 (top centre)
  scan.row(1)[2] = 255;  // θ = π/2: right → row 2, column 4
  PolarToCartesian p2c(g, 4, 8, 0.8);
  const std::vector<float> img = p2c.Convert(scan);
  EXPECT_FLOAT_EQ(img[0 * 5 + 2], 1.0f);
  EXPECT_FLOAT_EQ(img[2 * 5 + 4], 1.0f);
  EXPECT_FLOAT_EQ(img[4 * 5 + 2], 0.0f);  // behind: row 2 (θ = π) is dark
  EXPECT_FLOAT_EQ(img[2 * 5 + 0], 0.0f);  // left: row 3 (θ = 3π/2) is dark
  EXPECT_FLOAT_EQ(img[2 * 5 + 2], 0.0f);  // centre: u clipped to 0, bin 0 of row 0 is dark

  // The centre pixel has r = 0 → u clipped to 0. Its x is the SDK's −coords[2] = −0.0,
  // and atan2(+0, −0) = π, so it samples bin 0 of the row at θ = π (row 2), not row 0.
  scan.row(0)[0] = 17;
  scan.row(2)[0] = 51;
  EXPECT_FLOAT_EQ(p2c.Convert(scan)[2 * 5 + 2], 51 / 255.0f);
}

TEST(CartesianTest, EvenWidthUsesHalfPixelCentres) {
  // W = 4, 1 m/px: coordinates −1.5, −0.5, 0.5, 1.5 (no pixel at the sensor).
  CartesianGeometry g{4, 1.0};
  EXPECT_DOUBLE_EQ(g.HalfExtentM(), 1.5);
  // Pixel (0, 2): x = 1.5, y = 0.5 → r = √2.5, θ = atan2(0.5, 1.5).
  const double r = std::sqrt(2.5), theta = std::atan2(0.5, 1.5);
  const int a_count = 64;
  const double res = 0.1;
  const int bin = static_cast<int>(std::lround((r - res / 2) / res));
  const int az = static_cast<int>(std::lround(theta / (2 * M_PI / a_count)));
  PolarScan scan = MakeEmptyScan(a_count, 32, res);
  scan.row(az)[bin] = 255;
  const std::vector<float> img = PolarToCartesian(g, a_count, 32, res).Convert(scan);
  int best = 0;
  for (int p = 1; p < 16; ++p) if (img[p] > img[best]) best = p;
  EXPECT_EQ(best, 0 * 4 + 2);
  EXPECT_GT(img[best], 0.3f);
  EXPECT_NEAR(img[best], ReferencePixel(scan, g, 0, 2), 0.03);
}

TEST(CartesianTest, MatchesSdkFormulaOnRandomScan) {
  std::mt19937 rng(3);
  PolarScan scan = MakeEmptyScan(400, 400, 0.0432 * 4);
  for (auto& p : scan.power) p = static_cast<uint8_t>(rng());
  for (const CartesianGeometry g : {CartesianGeometry{64, 1.0}, CartesianGeometry{65, 0.9}}) {
    PolarToCartesian p2c = PolarToCartesian::ForScan(g, scan);
    const std::vector<float> img = p2c.Convert(scan);
    ASSERT_EQ(img.size(), static_cast<size_t>(g.width * g.width));
    double worst = 0;
    for (int i = 0; i < g.width; ++i) {
      for (int j = 0; j < g.width; ++j) {
        worst = std::max<double>(worst, std::abs(img[i * g.width + j] - ReferencePixel(scan, g, i, j)));
      }
    }
    // 1/64 pixel of rounding on each axis over neighbours that differ by at most 1.
    EXPECT_LT(worst, 2.0 / 64 + 1e-4) << "W=" << g.width;
  }
}

TEST(CartesianTest, ReproducesRemapQuantisationToOneThirtySecond) {
  // Power equal to the bin index makes the image value u/255 exactly, so the stored
  // value reveals the sampled u: cv::remap rounds it to a multiple of 1/32.
  PolarScan scan = MakeEmptyScan(16, 200, 0.25);
  for (int a = 0; a < 16; ++a) for (int b = 0; b < 200; ++b) scan.row(a)[b] = b;
  CartesianGeometry g{33, 0.37};
  const std::vector<float> img = PolarToCartesian(g, 16, 200, 0.25).Convert(scan);
  for (float value : img) {
    const double u32 = value * 255.0 * 32;
    ASSERT_NEAR(u32, std::round(u32), 2e-3) << value;
  }
}

TEST(CartesianTest, WrapsBetweenLastAndFirstAzimuth) {
  // Only row 0 is bright. A pixel halfway between the last azimuth (A−1)·Δθ and 2π
  // samples half of row A−1 and half of row 0 through the SDK's wrapped extra row.
  const int a_count = 8;
  PolarScan scan = MakeEmptyScan(a_count, 64, 1.0);
  for (int b = 0; b < 64; ++b) scan.row(0)[b] = 255;
  CartesianGeometry g{101, 1.0};  // coordinates −50..50 m
  const std::vector<float> img = PolarToCartesian(g, a_count, 64, 1.0).Convert(scan);
  // θ = 2π − Δθ/2 = 337.5°: find the pixel at radius ~40 m closest to that bearing.
  const double theta = 2 * M_PI - M_PI / a_count;
  const int i = 50 - static_cast<int>(std::lround(40 * std::cos(theta)));
  const int j = 50 + static_cast<int>(std::lround(40 * std::sin(theta)));
  EXPECT_NEAR(img[i * 101 + j], 0.5f, 0.05f);
  EXPECT_NEAR(img[i * 101 + j], ReferencePixel(scan, g, i, j), 1.0 / 32);
}

TEST(CartesianTest, CroppingToBinsNeededChangesNothing) {
  std::mt19937 rng(5);
  PolarScan scan = MakeEmptyScan(400, 3768, 0.0432);
  for (auto& p : scan.power) p = static_cast<uint8_t>(rng());
  CartesianGeometry g{128, 1.0};
  const int needed = g.BinsNeeded(0.0432);
  ASSERT_LT(needed, 3768);
  EXPECT_GE(needed, static_cast<int>(std::sqrt(2.0) * 63.5 / 0.0432));
  PolarScan cropped = MakeEmptyScan(400, needed, 0.0432);
  for (int a = 0; a < 400; ++a) std::copy(scan.row(a), scan.row(a) + needed, cropped.row(a));
  const std::vector<float> full = PolarToCartesian(g, 400, 3768, 0.0432).Convert(scan);
  const std::vector<float> crop = PolarToCartesian(g, 400, needed, 0.0432).Convert(cropped);
  EXPECT_EQ(full, crop);
  // A table for the full scan also accepts the cropped one (missing bins read as 0).
  EXPECT_EQ(PolarToCartesian(g, 400, 3768, 0.0432).Convert(cropped), full);
}

TEST(CartesianTest, FirstAzimuthOffsetShiftsTheImage) {
  // Azimuths starting at encoder count 7 (half a step): ForScan takes θ0 from the scan.
  PolarScan scan = MakeEmptyScan(400, 100, 1.0);
  for (int a = 0; a < 400; ++a) scan.azimuths_rad[a] = (a * 14 + 7) / 5600.0 * 2 * M_PI;
  std::mt19937 rng(9);
  for (auto& p : scan.power) p = static_cast<uint8_t>(rng());
  CartesianGeometry g{40, 2.0};
  const std::vector<float> img = PolarToCartesian::ForScan(g, scan).Convert(scan);
  double worst = 0;
  for (int i = 0; i < 40; ++i)
    for (int j = 0; j < 40; ++j)
      worst = std::max<double>(worst, std::abs(img[i * 40 + j] - ReferencePixel(scan, g, i, j)));
  EXPECT_LT(worst, 2.0 / 64 + 1e-4);
}

TEST(CartesianTest, CheckCompatibleRejectsWrongAzimuthCount) {
  PolarToCartesian p2c(CartesianGeometry{16, 1.0}, 400, 100, 0.5);
  EXPECT_TRUE(p2c.CheckCompatible(MakeEmptyScan(400, 50, 0.5)).ok());
  absl::Status wrong = p2c.CheckCompatible(MakeEmptyScan(399, 100, 0.5));
  ASSERT_FALSE(wrong.ok());
  EXPECT_NE(wrong.message().find("399"), std::string::npos);
}

}  // namespace
}  // namespace radarplace::radar

namespace radarplace::radar {
namespace {

// The SDK's pipeline run through OpenCV itself: float32 maps built as numpy builds them,
// the scan padded with its wrapped rows, then cv::remap(INTER_LINEAR, zero border).
// Our table walk must give the same floats.
std::vector<float> SdkThroughOpenCv(const PolarScan& scan, const CartesianGeometry& g) {
  const int w = g.width, a = scan.num_azimuths();
  const double m = g.HalfExtentM();
  std::vector<float> coords(w);
  for (int k = 0; k < w; ++k) coords[k] = static_cast<float>(k * (2.0 * m / (w - 1)) - m);
  coords[w - 1] = static_cast<float>(m);
  const float res = static_cast<float>(scan.range_resolution_m);
  const float az0 = static_cast<float>(scan.azimuths_rad[0]);
  const float step = static_cast<float>(scan.azimuths_rad[1]) - az0;
  cv::Mat map(w, w, CV_32FC2);
  for (int i = 0; i < w; ++i) {
    for (int j = 0; j < w; ++j) {
      const float y = coords[j], x = -coords[i];
      const float r = std::sqrt(y * y + x * x);
      float th = std::atan2(y, x);
      if (th < 0) th += static_cast<float>(2.0 * M_PI);
      float u = (r - res / 2.0f) / res;
      if (u < 0) u = 0;
      map.at<cv::Vec2f>(i, j) = cv::Vec2f(u, (th - az0) / step + 1.0f);
    }
  }
  cv::Mat padded(a + 2, scan.num_bins, CV_32F);
  for (int p = 0; p < a + 2; ++p) {
    const int row = p == 0 ? a - 1 : (p == a + 1 ? 0 : p - 1);
    for (int b = 0; b < scan.num_bins; ++b)
      padded.at<float>(p, b) = static_cast<float>(scan.at(row, b)) / 255.0f;
  }
  cv::Mat out;
  cv::remap(padded, out, map, cv::noArray(), cv::INTER_LINEAR, cv::BORDER_CONSTANT, 0);
  return std::vector<float>(out.begin<float>(), out.end<float>());
}

TEST(CartesianTest, EqualsCvRemapOfTheSdkMaps) {
  std::mt19937 rng(21);
  PolarScan scan = MakeEmptyScan(400, 600, 0.0432 * 3);
  for (int a = 0; a < 400; ++a) scan.azimuths_rad[a] = (a * 14 + 3) / 5600.0 * 2 * M_PI;
  for (auto& p : scan.power) p = static_cast<uint8_t>(rng());
  // Even and odd widths; the larger ones reach past the last bin (zero border).
  for (const CartesianGeometry g : {CartesianGeometry{128, 0.5}, CartesianGeometry{101, 0.8},
                                    CartesianGeometry{256, 0.5}}) {
    const std::vector<float> ours = PolarToCartesian::ForScan(g, scan).Convert(scan);
    const std::vector<float> sdk = SdkThroughOpenCv(scan, g);
    ASSERT_EQ(ours.size(), sdk.size());
    double worst = 0;
    for (size_t p = 0; p < ours.size(); ++p) worst = std::max<double>(worst, std::abs(ours[p] - sdk[p]));
    // Bitwise equal with Debian 12's OpenCV 4.6; the bound leaves room for a build whose
    // remap kernel sums with FMA.
    EXPECT_LT(worst, 1e-6) << "W=" << g.width;
  }
}

}  // namespace
}  // namespace radarplace::radar

#include "lib/radar/cartesian_cache.h"

namespace radarplace::radar {
namespace {

TEST(CartesianCacheTest, OneTableSetPerScanLayout) {
  std::mt19937 rng(4);
  PolarScan a = MakeEmptyScan(400, 200, 0.0432);
  for (auto& p : a.power) p = static_cast<uint8_t>(rng());
  PolarScan b = a;  // the encoder starts 7 counts later
  for (int k = 0; k < 400; ++k) b.azimuths_rad[k] = (k * 14 + 7) / 5600.0 * 2 * M_PI;
  const CartesianGeometry g{48, 1.0};
  PolarToCartesianCache cache(g, 4);
  std::vector<float> out_a(48 * 48), out_b(48 * 48);
  ASSERT_TRUE(cache.Convert(a, out_a.data()).ok());
  ASSERT_TRUE(cache.Convert(b, out_b.data()).ok());
  ASSERT_TRUE(cache.Convert(a, out_a.data()).ok());
  EXPECT_EQ(cache.tables_built(), 2u);
  EXPECT_EQ(out_a, PolarToCartesian::ForScan(g, a).Convert(a));
  EXPECT_EQ(out_b, PolarToCartesian::ForScan(g, b).Convert(b));
  EXPECT_NE(out_a, out_b);
  PolarScan bad = a;
  bad.valid.clear();
  EXPECT_FALSE(cache.Convert(bad, out_a.data()).ok());
}

// The server hands the cache double angles straight off the wire and Δθ = θ1 − θ0 in
// double; the trainer hands it the scan. Both must land on one table, the SDK's.
TEST(CartesianCacheTest, WireAnglesAndScanAnglesShareTheSdkTable) {
  PolarScan scan = MakeEmptyScan(400, 300, 0.0432);
  for (int k = 0; k < 400; ++k) scan.azimuths_rad[k] = (k * 14 + 3) / 5600.0 * 2 * M_PI;
  std::mt19937 rng(9);
  for (auto& p : scan.power) p = static_cast<uint8_t>(rng());
  const CartesianGeometry g{40, 1.0};
  PolarToCartesianCache cache(g, 4);
  const PolarLayout wire{400, 300, 0.0432, scan.azimuths_rad[0],
                         scan.azimuths_rad[1] - scan.azimuths_rad[0]};
  const auto from_wire = cache.Tables(wire);
  const auto from_scan = cache.Tables(scan);
  EXPECT_EQ(from_wire, from_scan);
  EXPECT_EQ(cache.tables_built(), 1u);
  std::vector<float> image(40 * 40);
  from_wire->Convert(scan.power.data(), scan.num_bins, image.data());
  EXPECT_EQ(image, PolarToCartesian::ForScan(g, scan).Convert(scan));
}

// Tables cover only the bins the image reaches: a whole sweep and its crop to those
// bins share one and give the same image.
TEST(CartesianCacheTest, WholeAndCroppedSweepsShareOneTable) {
  const CartesianGeometry g{32, 1.0};
  PolarScan whole = MakeEmptyScan(64, 900, 0.0432);
  std::mt19937 rng(2);
  for (auto& p : whole.power) p = static_cast<uint8_t>(rng());
  PolarToCartesianCache cache(g, 4);
  const int used = cache.BinsUsed(PolarLayout::Of(whole));
  ASSERT_EQ(used, g.BinsNeeded(0.0432));
  ASSERT_LT(used, 900);
  PolarScan cropped = MakeEmptyScan(64, used, 0.0432);
  for (int a = 0; a < 64; ++a) std::copy(whole.row(a), whole.row(a) + used, cropped.row(a));
  std::vector<float> a(32 * 32), b(32 * 32);
  ASSERT_TRUE(cache.Convert(whole, a.data()).ok());
  ASSERT_TRUE(cache.Convert(cropped, b.data()).ok());
  EXPECT_EQ(cache.tables_built(), 1u);
  EXPECT_EQ(cache.Tables(whole)->num_bins(), used);
  EXPECT_EQ(a, b);
  EXPECT_EQ(a, PolarToCartesian::ForScan(g, whole).Convert(whole));
}

// A step that is not a positive number means "no usable angles" to the tables and to
// the key alike, so such layouts share the 2π/A table instead of caching a black one.
TEST(CartesianCacheTest, NonPositiveOrNanStepsShareTheDefaultTable) {
  const CartesianGeometry g{16, 1.0};
  PolarToCartesianCache cache(g, 4);
  const auto by_default = cache.Tables(PolarLayout{64, 40, 0.5, 0.0, -1.0});
  EXPECT_EQ(cache.Tables(PolarLayout{64, 40, 0.5, 0.0, 0.0}), by_default);
  EXPECT_EQ(cache.Tables(PolarLayout{64, 40, 0.5, 0.0, std::nan("")}), by_default);
  EXPECT_EQ(cache.tables_built(), 1u);
  PolarScan scan = MakeEmptyScan(64, 40, 0.5);
  scan.power.assign(scan.power.size(), 200);
  std::vector<float> image(16 * 16);
  by_default->Convert(scan.power.data(), 40, image.data());
  EXPECT_GT(*std::max_element(image.begin(), image.end()), 0.5f);  // not a black table
  const PolarToCartesian nan_step(g, 64, 40, 0.5, 0.0, std::nan(""));
  EXPECT_EQ(nan_step.Convert(scan), image);
}

// Threads that miss on one new layout at once end up with one table between them.
TEST(CartesianCacheTest, RacingThreadsShareOneTable) {
  const CartesianGeometry g{96, 0.5};
  PolarToCartesianCache cache(g, 4);
  const PolarLayout layout{400, 300, 0.0432, 0.0, 2 * M_PI / 400};
  std::vector<std::shared_ptr<const PolarToCartesian>> got(8);
  std::vector<std::thread> threads;
  for (int t = 0; t < 8; ++t) threads.emplace_back([&, t] { got[t] = cache.Tables(layout); });
  for (auto& th : threads) th.join();
  EXPECT_EQ(cache.tables_cached(), 1u);
  for (const auto& tables : got) EXPECT_EQ(tables, got[0]);
}

// Scans with an angle that is not a number are refused before any table is built.
TEST(CartesianCacheTest, ScansWithNonFiniteAnglesAreRefused) {
  PolarScan scan = MakeEmptyScan(64, 40, 0.5);
  scan.azimuths_rad[1] = std::nan("");
  PolarToCartesianCache cache(CartesianGeometry{16, 1.0}, 4);
  std::vector<float> image(16 * 16);
  const absl::Status status = cache.Convert(scan, image.data());
  EXPECT_FALSE(status.ok());
  EXPECT_NE(status.message().find("azimuths_rad[1]"), std::string::npos) << status;
  EXPECT_EQ(cache.tables_built(), 0u);
}

// Bounded, least recently used out: a foray whose encoder start wanders scan by scan
// does not grow the cache without limit.
TEST(CartesianCacheTest, KeepsAtMostMaxTablesLeastRecentlyUsedOut) {
  const CartesianGeometry g{16, 1.0};
  PolarToCartesianCache cache(g, 2);
  auto layout = [](int start) {
    return PolarLayout{64, 40, 0.5, start / 5600.0 * 2 * M_PI, 14 / 5600.0 * 2 * M_PI};
  };
  const auto t0 = cache.Tables(layout(0));
  cache.Tables(layout(1));
  EXPECT_EQ(cache.Tables(layout(0)), t0);  // hit, and now the most recent
  cache.Tables(layout(2));                 // evicts start 1
  EXPECT_EQ(cache.tables_cached(), 2u);
  EXPECT_EQ(cache.tables_built(), 3u);
  EXPECT_EQ(cache.Tables(layout(0)), t0);
  EXPECT_EQ(cache.tables_built(), 3u);
  cache.Tables(layout(1));
  EXPECT_EQ(cache.tables_built(), 4u);
  EXPECT_EQ(cache.tables_cached(), 2u);
}

}  // namespace
}  // namespace radarplace::radar

namespace radarplace::radar {
namespace {

TEST(CartesianTest, DegenerateLayoutsGiveBlackImagesNotCrashes) {
  EXPECT_EQ(PolarToCartesian(CartesianGeometry{0, 1.0}, 400, 10, 0.1).Convert(MakeEmptyScan(400, 10, 0.1)).size(), 0u);
  PolarScan one = MakeEmptyScan(1, 4, 0.1);
  one.power.assign(4, 255);
  PolarToCartesian p2c = PolarToCartesian::ForScan(CartesianGeometry{8, 0.1}, one);
  EXPECT_EQ(p2c.num_azimuths(), 1);
  const std::vector<float> zero_res =
      PolarToCartesian(CartesianGeometry{4, 1.0}, 8, 8, 0.0).Convert(MakeEmptyScan(8, 8, 1.0));
  for (float v : zero_res) EXPECT_EQ(v, 0.0f);
}

}  // namespace
}  // namespace radarplace::radar
