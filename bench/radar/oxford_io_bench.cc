// Oxford PNG I/O, side by side in one run: WriteOxfordScan (OpenCV's speed preset:
// zlib 1, RLE, SUB filter) vs an explicit IMWRITE_PNG_COMPRESSION of 1 and of 3 (default
// strategy, adaptive filters), read back, and file size; plus the CroppedScanCache hit path.
// The simulator writes thousands of scans, the trainer reads them: both rates matter.
// Usage: radar_io_bench [scans = 8]
#include <stdlib.h>
#include <sys/stat.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "lib/radar/foray.h"
#include "lib/radar/oxford_png.h"
#include "lib/radar/scan_cache.h"

namespace {

using namespace radarplace::radar;
using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

size_t FileSize(const std::string& path) {
  struct stat st;
  return ::stat(path.c_str(), &st) == 0 ? static_cast<size_t>(st.st_size) : 0;
}

}  // namespace

int main(int argc, char** argv) {
  const int n = argc > 1 ? std::max(1, std::atoi(argv[1])) : 8;
  char dir_template[] = "/tmp/radar_io_bench_XXXXXX";
  const std::string dir = ::mkdtemp(dir_template);
  ::mkdir((dir + "/radar").c_str(), 0755);
  std::mt19937 rng(5);
  std::vector<PolarScan> scans;
  for (int k = 0; k < n; ++k) {  // speckle floor + sparse bright returns, like real scans
    PolarScan s = MakeEmptyScan(kOxfordAzimuths, kOxfordBins, kOxfordRangeResolutionM,
                                1000000 + k * 250000);
    for (auto& p : s.power) p = static_cast<uint8_t>(rng() % 40);
    for (int a = 0; a < s.num_azimuths(); ++a) {
      s.azimuth_timestamps_us[a] = s.timestamp_us + a * 625;
      for (int t = 0; t < 30; ++t) s.row(a)[rng() % s.num_bins] = static_cast<uint8_t>(150 + rng() % 100);
    }
    scans.push_back(std::move(s));
  }
  std::ofstream index(dir + "/radar.timestamps");
  size_t bytes_level1 = 0;
  auto start = Clock::now();
  for (const PolarScan& s : scans) {
    const std::string path = dir + "/radar/" + std::to_string(s.timestamp_us) + ".png";
    if (!WriteOxfordScan(path, s).ok()) return 1;
    bytes_level1 += FileSize(path);
    index << s.timestamp_us << " 1\n";
  }
  index.close();
  const double write_level1 = n / Seconds(start);

  // The same pixels through explicit zlib levels.
  std::vector<uint8_t> pixels(static_cast<size_t>(kOxfordAzimuths) * (kOxfordBins + 11), 0);
  double explicit_rate[2];
  size_t explicit_bytes[2] = {0, 0};
  const int levels[2] = {1, 3};
  for (int l = 0; l < 2; ++l) {
    start = Clock::now();
    for (int k = 0; k < n; ++k) {
      for (int a = 0; a < kOxfordAzimuths; ++a)
        std::copy(scans[k].row(a), scans[k].row(a) + kOxfordBins,
                  pixels.data() + static_cast<size_t>(a) * (kOxfordBins + 11) + 11);
      const cv::Mat image(kOxfordAzimuths, kOxfordBins + 11, CV_8UC1, pixels.data());
      const std::string path = dir + "/explicit_level.png";
      cv::imwrite(path, image, {cv::IMWRITE_PNG_COMPRESSION, levels[l]});
      explicit_bytes[l] += FileSize(path);
    }
    explicit_rate[l] = n / Seconds(start);
  }

  absl::StatusOr<Foray> foray = Foray::Open(dir);
  if (!foray.ok()) {
    std::fprintf(stderr, "%s\n", std::string(foray.status().message()).c_str());
    return 1;
  }
  start = Clock::now();
  for (size_t k = 0; k < foray->size(); ++k) if (!foray->ReadScan(k).ok()) return 1;
  const double read_rate = n / Seconds(start);

  CroppedScanCache cache(std::make_shared<const Foray>(*foray), CartesianGeometry{256, 0.5},
                         size_t{1} << 30);
  for (int k = 0; k < n; ++k) cache.Get(k).IgnoreError();
  start = Clock::now();
  int hits = 0;
  while (Seconds(start) < 0.2) for (int k = 0; k < n; ++k, ++hits) cache.Get(k).IgnoreError();
  const double hit_rate = hits / Seconds(start);

  std::printf("Oxford polar PNG I/O, %d scans of %d x %d\n", n, kOxfordAzimuths, kOxfordBins + 11);
  std::printf("%-34s %12s %12s\n", "case", "scans/s", "MB per scan");
  std::printf("%-34s %12.1f %12.2f\n", "WriteOxfordScan (speed preset)", write_level1, bytes_level1 / 1e6 / n);
  for (int l = 0; l < 2; ++l) {
    std::printf("write, explicit zlib level %d       %12.1f %12.2f\n", levels[l], explicit_rate[l],
                explicit_bytes[l] / 1e6 / n);
  }
  std::printf("%-34s %12.1f\n", "read + decode (Foray::ReadScan)", read_rate);
  std::printf("%-34s %12.0f   (%d bins kept of %d)\n", "CroppedScanCache hit", hit_rate,
              cache.bins_kept(), kOxfordBins);
  std::printf("WriteOxfordScan vs explicit level 1: %.2fx faster\n", write_level1 / explicit_rate[0]);
  for (size_t k = 0; k < foray->size(); ++k) std::remove(foray->scan_path(k).c_str());
  std::remove((dir + "/explicit_level.png").c_str());
  std::remove((dir + "/radar.timestamps").c_str());
  ::rmdir((dir + "/radar").c_str());
  ::rmdir(dir.c_str());
  return 0;
}
