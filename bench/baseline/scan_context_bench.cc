// What Scan Context re-ranking costs the services, side by side in one run with the work
// each already does for a query scan:
//   embedding service: describing an Oxford-size polar scan (400 × 3768 bins, to the
//     shipped model's 89.8 m) against converting it to the model's 128 px × 1 m image;
//   map service: decoding and aligning 10 stored descriptors (the default shortlist)
//     against one route search (flat, d = 256, 50 candidates re-ranked by KL) on a
//     route of 5,000 places.
// Single-threaded. Usage: scan_context_bench [seconds_per_case = 1.0]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <random>
#include <vector>

#include "lib/baseline/scan_context.h"
#include "lib/place/route_index.h"
#include "lib/radar/cartesian.h"
#include "lib/radar/polar_scan.h"

namespace {

namespace rp = radarplace;

rp::radar::PolarScan RadarLikeScan(uint32_t seed) {
  std::mt19937 rng(seed);
  rp::radar::PolarScan s = rp::radar::MakeEmptyScan(
      rp::radar::kOxfordAzimuths, rp::radar::kOxfordBins, rp::radar::kOxfordRangeResolutionM);
  for (auto& p : s.power) p = static_cast<uint8_t>(rng() % 40);
  for (int a = 0; a < s.num_azimuths(); ++a) {
    for (int t = 0; t < 20; ++t) s.row(a)[rng() % s.num_bins] = static_cast<uint8_t>(150 + rng() % 100);
  }
  return s;
}

// Microseconds per call of `fn(i)`, run until `seconds` pass.
double MicrosPerCall(double seconds, const std::function<void(int)>& fn) {
  using Clock = std::chrono::steady_clock;
  fn(0);
  const auto start = Clock::now();
  int64_t done = 0;
  double elapsed = 0;
  do {
    fn(static_cast<int>(done));
    ++done;
    elapsed = std::chrono::duration<double>(Clock::now() - start).count();
  } while (elapsed < seconds);
  return 1e6 * elapsed / done;
}

}  // namespace

int main(int argc, char** argv) {
  const double seconds = argc > 1 ? std::atof(argv[1]) : 1.0;
  std::vector<rp::radar::PolarScan> scans;
  for (uint32_t k = 0; k < 4; ++k) scans.push_back(RadarLikeScan(k));

  rp::radar::CartesianGeometry geometry;
  geometry.width = 128;
  geometry.metres_per_pixel = 1.0;
  const double range_m = geometry.HalfExtentM() * std::sqrt(2.0);
  rp::baseline::ScanContextOptions options;
  options.max_range_m = range_m;
  const auto tables = rp::radar::PolarToCartesian::ForScan(geometry, scans[0]);
  std::vector<float> image(static_cast<size_t>(geometry.width) * geometry.width);
  const double convert_us = MicrosPerCall(seconds, [&](int i) {
    tables.Convert(scans[i % 4].power.data(), scans[i % 4].num_bins, image.data());
  });
  const double describe_us = MicrosPerCall(seconds, [&](int i) {
    auto sc = rp::baseline::MakeScanContext(scans[i % 4], options);
    if (!sc.ok()) std::abort();
  });

  std::vector<std::string> stored;
  for (const auto& s : scans) {
    stored.push_back(rp::baseline::ScanContextCellBytes(*rp::baseline::MakeScanContext(s, options)));
  }
  const rp::baseline::ScanContext query = *rp::baseline::MakeScanContext(scans[0], options);
  volatile float sink = 0;
  const double rerank_us = MicrosPerCall(seconds, [&](int i) {
    for (int c = 0; c < 10; ++c) {
      auto place = rp::baseline::ScanContextFromCellBytes(40, 120, stored[(i + c) % 4]);
      sink = sink + rp::baseline::ScanContextDistance(query, *place).distance;
    }
  });

  const int d = 256, places = 5000;
  rp::place::RouteIndex index(d);
  std::mt19937 rng(7);
  std::normal_distribution<float> g(0, 1);
  std::vector<rp::place::Place> batch;
  for (int p = 0; p < places; ++p) {
    rp::place::Place place;
    place.mean.resize(d);
    double nn = 0;
    for (float& v : place.mean) nn += std::pow(v = g(rng), 2);
    for (float& v : place.mean) v = static_cast<float>(v / std::sqrt(nn));
    place.variance.assign(d, 1e-3f);
    place.timestamp_us = p;
    batch.push_back(std::move(place));
  }
  if (!index.AddBatch(std::move(batch)).ok()) std::abort();
  rp::place::Place probe = *index.GetPlace(17);
  rp::place::SearchOptions search;
  search.top_k = 10;
  search.num_candidates = 50;
  const double search_us = MicrosPerCall(seconds, [&](int) {
    auto found = index.Search(probe.mean.data(), probe.variance.data(), search);
    if (!found.ok()) std::abort();
  });

  std::printf("embedding service, per polar scan (400 x 3768 bins):\n");
  std::printf("  polar -> 128 px image      %8.1f us\n", convert_us);
  std::printf("  Scan Context to %.1f m     %8.1f us   %.2fx the conversion\n", range_m,
              describe_us, describe_us / convert_us);
  std::printf("map service, per query:\n");
  std::printf("  route search (5,000 places, d = 256, 50 by KL) %8.1f us\n", search_us);
  std::printf("  re-rank 10 by Scan Context                     %8.1f us   %.2fx the search\n",
              rerank_us, rerank_us / search_us);
  return 0;
}
