// Scans per second converted polar → Cartesian, side by side in one run:
//   ours        PolarToCartesian (tables built once; uint8 power in, float out)
//   warpPolar   cv::warpPolar(WARP_INVERSE_MAP | WARP_FILL_OUTLIERS, INTER_LINEAR), which
//               recomputes its maps for every call, on the same scans and output size:
//               float input (as the SDK feeds cv2), uint8 input, and float cropped to the
//               bins the image needs.
// Both run single-threaded (cv::setNumThreads(1)) so the ratio compares algorithms.
// Usage: radar_p2c_bench [seconds_per_case = 1.0]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "lib/radar/cartesian.h"
#include "lib/radar/polar_scan.h"

namespace {

using radarplace::radar::CartesianGeometry;
using radarplace::radar::PolarScan;
using radarplace::radar::PolarToCartesian;

// Radar-like scans: speckle floor plus a few bright returns per azimuth.
std::vector<PolarScan> MakeScans(int n) {
  std::mt19937 rng(42);
  std::vector<PolarScan> scans;
  for (int k = 0; k < n; ++k) {
    PolarScan s = radarplace::radar::MakeEmptyScan(radarplace::radar::kOxfordAzimuths,
                                                   radarplace::radar::kOxfordBins,
                                                   radarplace::radar::kOxfordRangeResolutionM);
    for (auto& p : s.power) p = static_cast<uint8_t>(rng() % 40);
    for (int a = 0; a < s.num_azimuths(); ++a)
      for (int t = 0; t < 20; ++t) s.row(a)[rng() % s.num_bins] = static_cast<uint8_t>(150 + rng() % 100);
    scans.push_back(std::move(s));
  }
  return scans;
}

// Runs `convert(scan_index)` until `seconds` pass; returns scans per second.
double Rate(double seconds, int num_scans, const std::function<void(int)>& convert) {
  using Clock = std::chrono::steady_clock;
  for (int k = 0; k < num_scans; ++k) convert(k);  // warm up
  const auto start = Clock::now();
  int64_t done = 0;
  double elapsed = 0;
  do {
    for (int k = 0; k < num_scans; ++k) convert(k);
    done += num_scans;
    elapsed = std::chrono::duration<double>(Clock::now() - start).count();
  } while (elapsed < seconds);
  return done / elapsed;
}

}  // namespace

int main(int argc, char** argv) {
  const double seconds = argc > 1 ? std::atof(argv[1]) : 1.0;
  cv::setNumThreads(1);
  const int kScans = 4;
  const std::vector<PolarScan> scans = MakeScans(kScans);
  std::vector<cv::Mat> as_float, as_bytes;
  for (const PolarScan& s : scans) {
    cv::Mat bytes(s.num_azimuths(), s.num_bins, CV_8UC1, const_cast<uint8_t*>(s.power.data()));
    cv::Mat f;
    bytes.convertTo(f, CV_32F, 1.0 / 255);
    as_bytes.push_back(bytes);
    as_float.push_back(f);
  }
  std::printf("polar->Cartesian, %d x %d Oxford-shaped scans, 1 thread, %.1f s per case\n",
              scans[0].num_azimuths(), scans[0].num_bins, seconds);
  std::printf("%-16s %12s %14s %14s %14s %9s\n", "geometry", "ours scans/s", "warpPolar f32",
              "warpPolar u8", "wP f32 crop", "ours/f32");
  for (const CartesianGeometry g : {CartesianGeometry{256, 0.5}, CartesianGeometry{128, 1.0},
                                    CartesianGeometry{512, 0.25}}) {
    const double res = scans[0].range_resolution_m;
    const auto build_start = std::chrono::steady_clock::now();
    const PolarToCartesian p2c = PolarToCartesian::ForScan(g, scans[0]);
    const double build_ms = 1e3 * std::chrono::duration<double>(
                                      std::chrono::steady_clock::now() - build_start).count();
    std::vector<float> out(static_cast<size_t>(g.width) * g.width);
    const double ours = Rate(seconds, kScans, [&](int k) { p2c.Convert(scans[k], out.data()); });

    const cv::Size size(g.width, g.width);
    const cv::Point2f centre(g.width / 2.0f, g.width / 2.0f);
    const int flags = cv::INTER_LINEAR | cv::WARP_INVERSE_MAP | cv::WARP_FILL_OUTLIERS;
    const double full_radius_px = scans[0].num_bins * res / g.metres_per_pixel;
    cv::Mat dst;
    const double wp_float = Rate(seconds, kScans, [&](int k) {
      cv::warpPolar(as_float[k], dst, size, centre, full_radius_px, flags);
    });
    const double wp_bytes = Rate(seconds, kScans, [&](int k) {
      cv::warpPolar(as_bytes[k], dst, size, centre, full_radius_px, flags);
    });
    const int needed = std::min(g.BinsNeeded(res), scans[0].num_bins);
    const double crop_radius_px = needed * res / g.metres_per_pixel;
    const double wp_crop = Rate(seconds, kScans, [&](int k) {
      cv::warpPolar(as_float[k](cv::Rect(0, 0, needed, as_float[k].rows)), dst, size, centre,
                    crop_radius_px, flags);
    });
    char name[32];
    std::snprintf(name, sizeof(name), "W=%d %.2fm/px", g.width, g.metres_per_pixel);
    std::printf("%-16s %12.0f %14.0f %14.0f %14.0f %8.1fx   (tables built once in %.0f ms)\n",
                name, ours, wp_float, wp_bytes, wp_crop, ours / wp_float, build_ms);
  }
  return 0;
}
