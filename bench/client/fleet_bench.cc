// What a fleet costs, measured side by side in one run:
//  1. bytes per scan each way and the vehicle's preparation time, for an Oxford-size
//     sweep (400 × 3768) sent whole, cropped to the bins the model reads, or as the
//     model's 8-bit Cartesian image (lite W=128 at 1 m/px; paper W=256 at 0.5 m/px);
//  2. the map shard's localization cost per query against one route of N places at
//     d = 256 (lite) and d = 4096 (paper), queries sent as precomputed families so the
//     number is the map's own (FAISS candidates + KL re-ranking + gRPC), with 1 and 2
//     concurrent callers.
// The embedding network's cost per scan is bench/model's (family_bench).
//
//   fleet_bench [--places N] [--queries Q]
#include <chrono>
#include <cstdio>
#include <cstring>
#include <memory>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "client/latency_recorder.h"
#include "client/radarplace_client.h"
#include "client/scan_preparation.h"
#include "lib/radar/polar_scan.h"
#include "server/server.h"
#include "server/testing/fake_embedder.h"

namespace rc = radarplace::client;
namespace v1 = radarplace::v1;

namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point since) {
  return std::chrono::duration<double>(Clock::now() - since).count();
}

radarplace::radar::PolarScan OxfordScan(uint64_t seed) {
  auto scan = radarplace::radar::MakeEmptyScan(400, 3768, 0.0432, 1'600'000'000'000'000);
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> power(0, 80);
  for (auto& p : scan.power) p = static_cast<uint8_t>(power(rng));
  for (int a = 0; a < 400; ++a) scan.azimuth_timestamps_us[a] = scan.timestamp_us + a * 625;
  return scan;
}

void PreparationTable() {
  std::printf("== bytes per scan and preparation time (Oxford sweep 400 x 3768) ==\n");
  std::printf("%-26s %12s %10s %12s\n", "geometry / sent as", "request B", "vs polar", "prepare ms");
  const auto scan = OxfordScan(1);
  struct Geometry { const char* name; uint32_t width; double mpp; };
  for (Geometry g : {Geometry{"lite W=128 1.0 m/px", 128, 1.0}, Geometry{"paper W=256 0.5 m/px", 256, 0.5}}) {
    v1::ModelInfo info;
    info.set_width(g.width);
    info.set_metres_per_pixel(g.mpp);
    size_t polar_bytes = 0;
    for (auto kind : {rc::Preparation::kPolar, rc::Preparation::kCropped, rc::Preparation::kCartesian}) {
      rc::ScanPreparer preparer(kind, info);
      (void)preparer.Prepare(scan);  // build tables once
      const int reps = 20;
      const auto t0 = Clock::now();
      size_t bytes = 0;
      for (int i = 0; i < reps; ++i) {
        v1::LocalizeRequest request;
        request.set_route_id("route-0001");
        *request.mutable_scan() = *preparer.Prepare(scan);
        bytes = request.ByteSizeLong();
      }
      const double ms = Seconds(t0) * 1e3 / reps;
      if (kind == rc::Preparation::kPolar) polar_bytes = bytes;
      std::printf("%-20s %-5s %12zu %9.3fx %12.2f\n", g.name, rc::PreparationName(kind), bytes,
                  static_cast<double>(bytes) / polar_bytes, ms);
    }
  }
}

struct MapResult {
  double upload_s = 0;
  rc::LatencySummary latency[2];
  double qps[2] = {0, 0};
  size_t response_bytes = 0;
};

MapResult MeasureMap(int dim, int places, int queries) {
  MapResult result;
  radarplace::server::testing::FakeEmbedderOptions fake;
  fake.dim = dim;
  auto embedder = std::make_shared<radarplace::server::testing::FakeEmbedder>(fake);
  radarplace::server::ServerOptions options;
  options.embedder = embedder;
  char dir[] = "/tmp/fleet-bench-XXXXXX";
  options.data_dir = ::mkdtemp(dir);
  options.threads = 8;
  options.max_message_bytes = 64 << 20;
  auto server = radarplace::server::StartServer(options);
  if (!server.ok()) {
    std::fprintf(stderr, "fleet_bench: %s\n", std::string(server.status().message()).c_str());
    std::exit(1);
  }
  rc::ClientOptions client_options;
  client_options.map_targets = {(*server)->target()};
  auto client = std::move(*rc::RadarplaceClient::Create(client_options));
  const std::string model_id = client->GetModelInfo()->model_id();

  std::mt19937 rng(dim);
  std::normal_distribution<float> normal;
  auto family = [&](v1::Embedding* e) {
    e->set_model_id(model_id);
    e->set_samples(24);
    std::vector<float> mean(dim);
    double norm = 0;
    for (auto& m : mean) { m = normal(rng); norm += m * m; }
    for (auto& m : mean) m /= std::sqrt(norm);
    for (int k = 0; k < dim; ++k) {
      e->add_mean(mean[k]);
      e->add_variance(1e-4f * (1.0f + std::abs(normal(rng))));
    }
  };
  class Synthetic : public rc::TeachPlaceSource {
   public:
    Synthetic(int n, std::function<void(v1::Embedding*)> make) : n_(n), make_(std::move(make)) {}
    size_t size() const override { return n_; }
    absl::Status Read(size_t i, v1::TeachPlace* place) override {
      place->mutable_pose()->set_x_m(static_cast<double>(i));
      make_(place->mutable_embedding());
      place->mutable_embedding()->set_timestamp_us(1'600'000'000'000'000 + i * 250'000);
      return absl::OkStatus();
    }
   private:
    size_t n_;
    std::function<void(v1::Embedding*)> make_;
  } source(places, family);
  v1::TeachRunHeader header;
  header.set_route_id("route-0001");
  header.set_run_name("synthetic");
  auto t0 = Clock::now();
  auto uploaded = client->UploadTeachRun(header, source);
  result.upload_s = Seconds(t0);
  if (!uploaded.ok()) {
    std::fprintf(stderr, "fleet_bench: upload: %s\n", std::string(uploaded.status().message()).c_str());
    std::exit(1);
  }
  std::vector<v1::LocalizeRequest> requests(64);
  for (auto& r : requests) {
    r.set_route_id("route-0001");
    family(r.mutable_embedding());
  }
  for (int callers : {1, 2}) {
    rc::LatencyRecorder latency;
    std::vector<std::thread> threads;
    t0 = Clock::now();
    for (int c = 0; c < callers; ++c) {
      threads.emplace_back([&, c] {
        for (int q = c; q < queries; q += callers) {
          const auto start = Clock::now();
          size_t received = 0;
          auto response = client->LocalizeScan(requests[q % requests.size()], nullptr, &received);
          if (!response.ok()) std::exit(1);
          latency.Add(Seconds(start));
          result.response_bytes = received;
        }
      });
    }
    for (auto& t : threads) t.join();
    result.qps[callers - 1] = queries / Seconds(t0);
    result.latency[callers - 1] = latency.Summarize();
  }
  (*server)->Shutdown(absl::Seconds(1));
  std::string rm = std::string("rm -rf ") + dir;
  (void)std::system(rm.c_str());
  return result;
}

}  // namespace

int main(int argc, char** argv) {
  int places = 4000, queries = 200;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--places")) places = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--queries")) queries = std::atoi(argv[i + 1]);
  }
  PreparationTable();
  std::printf("\n== map shard: one route of %d places, queries as families (map cost only) ==\n", places);
  std::printf("%-8s %10s %12s %12s %12s %12s %12s\n", "d", "upload s", "1 caller p50", "p99 ms",
              "1 caller q/s", "2 callers q/s", "ratio 4096/256");
  double base_qps = 0;
  for (int dim : {256, 4096}) {
    const MapResult r = MeasureMap(dim, places, queries);
    if (dim == 256) base_qps = r.qps[0];
    std::printf("%-8d %10.2f %10.2f ms %12.2f %12.1f %12.1f %12.2f\n", dim, r.upload_s,
                r.latency[0].p50_s * 1e3, r.latency[0].p99_s * 1e3, r.qps[0], r.qps[1],
                base_qps / r.qps[0]);
  }
  std::printf("(per-place memory: (d + d) floats for mean and variance = %d B at d=4096)\n",
              2 * 4096 * 4);
  return 0;
}
