// What radar odometry costs per scan pair, side by side in one run with what the map
// service already spends on a scan:
//   odometry    ScanOdometry::Estimate (the fan of yaw changes, each a warp and a
//               phase correlation, plus the refinement)
//   one corr    a single cv::phaseCorrelate of the same images (the fan's unit cost)
//   decode      one Oxford-shaped polar scan converted to the same Cartesian image
//               (PolarToCartesian, tables built once), which the server does per scan
// at the shipped model's 128 px and the paper's 256 px, one thread.
// Usage: radar_odometry_bench [seconds_per_case = 1.0]
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <random>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "lib/radar/cartesian.h"
#include "lib/radar/polar_scan.h"
#include "lib/radar/scan_odometry.h"
#include "tests/radar/scene_images.h"

namespace {

double MicrosPerCall(double seconds, const std::function<void()>& fn) {
  using Clock = std::chrono::steady_clock;
  fn();  // warm up
  const auto start = Clock::now();
  int64_t calls = 0;
  double elapsed = 0;
  do {
    fn();
    ++calls;
    elapsed = std::chrono::duration<double>(Clock::now() - start).count();
  } while (elapsed < seconds);
  return 1e6 * elapsed / static_cast<double>(calls);
}

}  // namespace

int main(int argc, char** argv) {
  const double seconds = argc > 1 ? std::atof(argv[1]) : 1.0;
  cv::setNumThreads(1);
  namespace radar = radarplace::radar;
  radar::PolarScan polar = radar::MakeEmptyScan(radar::kOxfordAzimuths, radar::kOxfordBins,
                                                radar::kOxfordRangeResolutionM);
  std::mt19937 rng(3);
  for (auto& p : polar.power) p = static_cast<uint8_t>(rng() % 40);
  std::printf("radar odometry per scan pair, 1 thread, %.1f s per case (microseconds)\n", seconds);
  std::printf("%-12s %12s %12s %12s %14s %14s\n", "geometry", "odometry", "one corr", "decode",
              "odo/one corr", "odo/decode");
  for (const radar::CartesianGeometry g : {radar::CartesianGeometry{128, 1.0},
                                          radar::CartesianGeometry{256, 0.5}}) {
    const auto scene = radarplace::testing_util::RandomScene(600, 2.5 * g.width * g.metres_per_pixel, 9);
    const auto a = radarplace::testing_util::RenderScene(scene, 0, 0, 0, g.width, g.metres_per_pixel);
    const auto b = radarplace::testing_util::RenderScene(scene, 1.9, 0.1, 0.05, g.width, g.metres_per_pixel);
    const radar::ScanOdometry odometry(g.width, g.metres_per_pixel);
    const double odo = MicrosPerCall(seconds, [&] { (void)odometry.Estimate(a.data(), b.data()); });
    const cv::Mat ma(g.width, g.width, CV_32F, const_cast<float*>(a.data()));
    const cv::Mat mb(g.width, g.width, CV_32F, const_cast<float*>(b.data()));
    cv::Mat window;
    cv::createHanningWindow(window, ma.size(), CV_32F);
    const double one = MicrosPerCall(seconds, [&] { (void)cv::phaseCorrelate(ma, mb, window); });
    const radar::PolarToCartesian table = radar::PolarToCartesian::ForScan(g, polar);
    std::vector<float> out(static_cast<size_t>(g.width) * g.width);
    const double decode = MicrosPerCall(seconds, [&] { table.Convert(polar, out.data()); });
    std::printf("%4d @ %.1f m %12.0f %12.0f %12.0f %13.1fx %13.1fx\n", g.width, g.metres_per_pixel,
                odo, one, decode, odo / one, odo / decode);
  }
  return 0;
}
