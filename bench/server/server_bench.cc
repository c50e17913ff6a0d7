// server_bench: what the gRPC service costs on top of the work it does.
//
//  1. LocalizeScan latency p50/p99 and throughput at 1, 4 and 16 concurrent clients on a
//     --places route, through gRPC on loopback and the same search in-process (validate
//     the family, FAISS over means, KL re-rank of --candidates): ratio = service overhead.
//  2. Route search alone (FAISS + KL re-rank) at 10k and 100k places.
//  3. Embedding throughput with and without dynamic batching: 16 clients, one scan per
//     request, max_batch 1 vs --max-batch. With --model-dir the real model runs; without,
//     the fake model with a fixed per-call cost (--fake-call-us) and per-image cost
//     (--fake-image-us) stands in for a network whose batches amortise a fixed cost.
//
// Queries are stored families plus noise, so both paths do identical work.
#include <grpcpp/grpcpp.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <random>
#include <thread>
#include <vector>

#include "absl/strings/str_format.h"
#include "lib/common/arg_parser.h"
#include "lib/model/embedder.h"
#include "radarplace/v1/embedding.grpc.pb.h"
#include "radarplace/v1/map.grpc.pb.h"
#include "server/localizer.h"
#include "server/route_store.h"
#include "server/server.h"
#include "server/testing/fake_embedder.h"
#include "spdlog/spdlog.h"

namespace rs = radarplace::server;
namespace v1 = radarplace::v1;
using Clock = std::chrono::steady_clock;

namespace {

struct Stats {
  double p50_us = 0, p99_us = 0, per_second = 0;
};

Stats Summarise(std::vector<double> latencies_us, double wall_s) {
  std::sort(latencies_us.begin(), latencies_us.end());
  Stats s;
  if (latencies_us.empty()) return s;
  s.p50_us = latencies_us[latencies_us.size() / 2];
  s.p99_us = latencies_us[std::min(latencies_us.size() - 1, latencies_us.size() * 99 / 100)];
  s.per_second = latencies_us.size() / wall_s;
  return s;
}

// Runs `clients` threads, each calling `work(client, i)` `per_client` times.
template <typename Work>
Stats RunClients(int clients, int per_client, Work work) {
  std::vector<std::vector<double>> latencies(clients);
  std::vector<std::thread> threads;
  auto start = Clock::now();
  for (int c = 0; c < clients; ++c) {
    threads.emplace_back([&, c] {
      for (int i = 0; i < per_client; ++i) {
        auto t0 = Clock::now();
        work(c, i);
        latencies[c].push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
      }
    });
  }
  for (auto& t : threads) t.join();
  double wall = std::chrono::duration<double>(Clock::now() - start).count();
  std::vector<double> all;
  for (auto& l : latencies) all.insert(all.end(), l.begin(), l.end());
  return Summarise(std::move(all), wall);
}

std::vector<radarplace::place::Place> RandomPlaces(int n, int dim, uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> normal;
  std::uniform_real_distribution<float> spread(0.5e-3f, 2e-3f);
  std::vector<radarplace::place::Place> places(n);
  for (int i = 0; i < n; ++i) {
    auto& p = places[i];
    p.mean.resize(dim);
    p.variance.resize(dim);
    double norm = 0;
    for (int d = 0; d < dim; ++d) {
      p.mean[d] = normal(rng);
      norm += p.mean[d] * p.mean[d];
      p.variance[d] = spread(rng);
    }
    for (float& v : p.mean) v = static_cast<float>(v / std::sqrt(norm));
    p.timestamp_us = 1'600'000'000'000'000 + int64_t{i} * 250'000;
    p.pose.x = i;
    p.run = "bench";
  }
  return places;
}

v1::Embedding QueryNear(const radarplace::place::Place& p, const std::string& model_id,
                        std::mt19937& rng) {
  std::normal_distribution<float> noise(0.0f, 0.01f);
  v1::Embedding e;
  e.set_model_id(model_id);
  e.set_samples(24);
  for (size_t d = 0; d < p.mean.size(); ++d) {
    e.add_mean(p.mean[d] + noise(rng));
    e.add_variance(p.variance[d]);
  }
  return e;
}

void PrintRow(const char* what, int clients, const Stats& grpc_stats, const Stats& local) {
  std::printf("%-22s %3d clients | gRPC p50 %8.1f us p99 %8.1f us %8.0f/s | in-process p50 %8.1f us p99 %8.1f us %8.0f/s | p50 ratio %5.2fx, throughput ratio %5.2fx\n",
              what, clients, grpc_stats.p50_us, grpc_stats.p99_us, grpc_stats.per_second, local.p50_us,
              local.p99_us, local.per_second, grpc_stats.p50_us / std::max(1e-9, local.p50_us),
              local.per_second / std::max(1e-9, grpc_stats.per_second));
}

}  // namespace

int main(int argc, char** argv) {
  radarplace::ArgParser parser("server_bench", "gRPC service overhead, route search and dynamic batching");
  parser.Option("places", "N", "places on the localization route", "10000")
      .Option("dim", "D", "embedding length (lite model: 256)", "256")
      .Option("candidates", "K", "FAISS candidates re-ranked by KL", "50")
      .Option("requests", "N", "LocalizeScan calls per client count", "2000")
      .Option("model-dir", "DIR", "real model for the batching comparison")
      .Option("max-batch", "N", "dynamic batching limit", "16")
      .Option("queue-delay-us", "US", "dynamic batching delay", "2000")
      .Option("embed-requests", "N", "Embed calls per batching setting", "320")
      .Option("fake-call-us", "US", "fake model: fixed cost per network call", "4000")
      .Option("fake-image-us", "US", "fake model: cost per image", "500")
      .Option("search-sizes", "LIST", "comma-free list of route sizes for search alone", "")
      .Flag("skip-search", "skip the 10k/100k search-only section");
  if (auto s = parser.Parse(argc, argv); !s.ok() || parser.help_requested()) {
    std::fprintf(stderr, "%s\n%s", std::string(s.message()).c_str(), parser.Usage().c_str());
    return s.ok() ? 0 : 2;
  }
  spdlog::set_level(spdlog::level::err);
  const int places = static_cast<int>(*parser.GetInt("places"));
  const int dim = static_cast<int>(*parser.GetInt("dim"));
  const int candidates = static_cast<int>(*parser.GetInt("candidates"));
  const int requests = static_cast<int>(*parser.GetInt("requests"));
  double load[3] = {0, 0, 0};
  if (FILE* f = std::fopen("/proc/loadavg", "r")) {
    if (std::fscanf(f, "%lf %lf %lf", &load[0], &load[1], &load[2]) != 3) load[0] = -1;
    std::fclose(f);
  }
  std::printf("machine: %u hardware threads, load average %.2f (other work shares these cores)\n",
              std::thread::hardware_concurrency(), load[0]);

  // ---- 1. LocalizeScan over gRPC vs in-process ----
  char pattern[] = "/tmp/radarplace-bench-XXXXXX";
  const std::string data_dir = mkdtemp(pattern);
  const std::string model_id = "bench-model";
  auto route_places = RandomPlaces(places, dim, 1);
  {
    auto store = rs::RouteStore::Open(data_dir, {}, nullptr);
    rs::TeachRun run;
    run.header.set_route_id("bench");
    run.header.set_run_name("bench");
    run.model_id = model_id;
    run.dim = dim;
    run.places = route_places;
    auto committed = (*store)->Commit(std::move(run));
    if (!committed.ok()) {
      std::fprintf(stderr, "%s\n", std::string(committed.status().message()).c_str());
      return 1;
    }
  }
  auto store = rs::RouteStore::Open(data_dir, {}, nullptr);
  auto snapshot = (*store)->Get("bench");
  rs::ServerOptions options;
  options.embedding_service = false;
  options.embedding_target = "127.0.0.1:1";  // map only; queries are embeddings
  options.data_dir = data_dir;
  options.localize_candidates = candidates;
  auto server = rs::StartServer(options);
  if (!server.ok()) {
    std::fprintf(stderr, "%s\n", std::string(server.status().message()).c_str());
    return 1;
  }
  std::mt19937 rng(7);
  std::vector<v1::LocalizeRequest> queries(512);
  for (size_t q = 0; q < queries.size(); ++q) {
    queries[q].set_route_id("bench");
    queries[q].set_top_k(5);
    *queries[q].mutable_embedding() = QueryNear(route_places[rng() % places], model_id, rng);
  }
  std::printf("\nLocalizeScan on a %d-place route, d=%d, %d KL candidates, embedding queries:\n",
              places, dim, candidates);
  for (int clients : {1, 4, 16}) {
    std::vector<std::unique_ptr<v1::MapService::Stub>> stubs;
    for (int c = 0; c < clients; ++c) {
      // One channel per client, as separate vehicles would have.
      grpc::ChannelArguments args;
      args.SetInt("grpc.use_local_subchannel_pool", 1);
      stubs.push_back(v1::MapService::NewStub(grpc::CreateCustomChannel(
          (*server)->target(), grpc::InsecureChannelCredentials(), args)));
    }
    const int per_client = std::max(1, requests / clients);
    std::atomic<int> errors{0};
    auto over_grpc = [&] {
      return RunClients(clients, per_client, [&](int c, int i) {
        grpc::ClientContext context;
        v1::LocalizeResponse response;
        if (!stubs[c]->LocalizeScan(&context, queries[(c * 31 + i) % queries.size()], &response).ok()) ++errors;
      });
    };
    auto in_process = [&] {
      return RunClients(clients, per_client, [&](int c, int i) {
        const v1::LocalizeRequest& request = queries[(c * 31 + i) % queries.size()];
        if (!rs::ValidateFamily(request.embedding(), model_id, dim, "embedding").ok()) ++errors;
        auto response = rs::LocalizeFamily(*snapshot, {request.embedding()}, request.top_k(), candidates, {});
        if (!response.ok()) ++errors;
      });
    };
    // The machine is shared: alternate the two paths and keep each one's best round.
    Stats remote, local;
    for (int round = 0; round < 2; ++round) {
      Stats r = over_grpc();
      Stats l = in_process();
      if (round == 0 || r.per_second > remote.per_second) remote = r;
      if (round == 0 || l.per_second > local.per_second) local = l;
    }
    PrintRow("LocalizeScan", clients, remote, local);
    if (errors) std::printf("  (%d errors)\n", errors.load());
  }
  (*server)->Shutdown();

  // ---- 2. route search alone ----
  if (!parser.GetBool("skip-search")) {
    std::printf("\nRoute search alone (FAISS exact IP over means + KL re-rank of %d), 1 thread:\n",
                candidates);
    for (int n : {10'000, 100'000}) {
      radarplace::place::RouteIndex index(dim);
      auto ps = RandomPlaces(n, dim, 3);
      auto q = ps[17];
      (void)index.AddBatch(std::move(ps));
      radarplace::place::SearchOptions search;
      search.top_k = 5;
      search.num_candidates = candidates;
      const int reps = n > 50'000 ? 50 : 300;
      Stats s = RunClients(1, reps, [&](int, int) { (void)index.Search(q.mean.data(), q.variance.data(), search); });
      search.rerank = radarplace::place::Rerank::kCosine;
      Stats cosine = RunClients(1, reps, [&](int, int) { (void)index.Search(q.mean.data(), q.variance.data(), search); });
      std::printf("%7d places: FAISS+KL p50 %8.1f us p99 %8.1f us | FAISS only p50 %8.1f us | KL re-rank share %4.1f%%\n",
                  n, s.p50_us, s.p99_us, cosine.p50_us, 100.0 * (s.p50_us - cosine.p50_us) / s.p50_us);
    }
  }

  // ---- 3. dynamic batching ----
  std::shared_ptr<radarplace::model::Embedder> embedder;
  std::string model_name;
  if (!parser.Get("model-dir").empty()) {
    auto loaded = radarplace::model::LoadEmbedder(parser.Get("model-dir"));
    if (!loaded.ok()) {
      std::fprintf(stderr, "%s\n", std::string(loaded.status().message()).c_str());
      return 1;
    }
    embedder = std::move(*loaded);
    model_name = absl::StrFormat("model %s (%s, W=%d, d=%d)", embedder->info().model_id,
                                 embedder->info().backbone, embedder->info().width, embedder->info().dim);
  } else {
    rs::testing::FakeEmbedderOptions fake;
    fake.width = 128;
    fake.metres_per_pixel = 1.0;
    fake.call_latency_us = *parser.GetInt("fake-call-us");
    fake.image_latency_us = *parser.GetInt("fake-image-us");
    embedder = std::make_shared<rs::testing::FakeEmbedder>(fake);
    model_name = absl::StrFormat("fake model (%lld us per call + %lld us per image)",
                                 static_cast<long long>(fake.call_latency_us),
                                 static_cast<long long>(fake.image_latency_us));
  }
  const int w = embedder->info().width;
  v1::EmbedRequest embed;
  v1::CartesianImage* image = embed.add_scans()->mutable_cartesian();
  image->set_width(w);
  image->set_metres_per_pixel(embedder->info().metres_per_pixel);
  std::string pixels(static_cast<size_t>(w) * w, '\0');
  for (size_t i = 0; i < pixels.size(); ++i) pixels[i] = static_cast<char>((i * 2654435761u) >> 24);
  image->set_pixels(pixels);
  const int embed_requests = static_cast<int>(*parser.GetInt("embed-requests"));
  {
    // The network alone: is one call on n images cheaper than n calls on one?
    const int n = static_cast<int>(*parser.GetInt("max-batch"));
    std::vector<float> images(static_cast<size_t>(n) * w * w);
    for (size_t i = 0; i < images.size(); ++i) images[i] = static_cast<float>((i * 2654435761u) >> 24) / 255.0f;
    double single = 0, batched = 0;
    // On a thread of its own, as the batcher's workers call it.
    std::thread([&] {
      (void)embedder->Embed(images.data(), n, {});  // warm-up: first calls allocate
      (void)embedder->Embed(images.data(), 1, {});
      auto t0 = Clock::now();
      for (int i = 0; i < n; ++i) (void)embedder->Embed(images.data() + static_cast<size_t>(i) * w * w, 1, {});
      single = std::chrono::duration<double>(Clock::now() - t0).count();
      t0 = Clock::now();
      (void)embedder->Embed(images.data(), n, {});
      batched = std::chrono::duration<double>(Clock::now() - t0).count();
    }).join();
    std::printf("\nNetwork alone (T=%d): %d calls of 1 image %.1f ms, 1 call of %d images %.1f ms (%.2fx)\n",
                embedder->info().default_samples, n, single * 1e3, n, batched * 1e3, single / batched);
  }
  std::printf("\nEmbed throughput, 16 clients x 1 scan per request, %s:\n", model_name.c_str());
  double unbatched = 0;
  for (int max_batch : {1, static_cast<int>(*parser.GetInt("max-batch"))}) {
    rs::ServerOptions eo;
    eo.map_service = false;
    eo.embedder = embedder;
    eo.batching.max_batch = max_batch;
    eo.batching.max_queue_delay_us = *parser.GetInt("queue-delay-us");
    eo.batching.max_queue = 4096;
    auto es = rs::StartServer(eo);
    if (!es.ok()) return 1;
    auto stub = v1::EmbeddingService::NewStub(grpc::CreateChannel((*es)->target(), grpc::InsecureChannelCredentials()));
    std::atomic<int> errors{0};
    Stats s = RunClients(16, std::max(1, embed_requests / 16), [&](int, int) {
      grpc::ClientContext context;
      v1::EmbedResponse response;
      grpc::Status status = stub->Embed(&context, embed, &response);
      if (!status.ok() || response.embeddings_size() != 1 ||
          response.embeddings(0).mean_size() != embedder->info().dim) {
        if (errors++ == 0) std::printf("  first error: %s\n", status.error_message().c_str());
      }
    });
    if (max_batch == 1) unbatched = s.per_second;
    std::printf("max_batch %3d: %8.1f scans/s  p50 %9.1f us  p99 %9.1f us  (%.2fx of unbatched), %d errors\n",
                max_batch, s.per_second, s.p50_us, s.p99_us, s.per_second / std::max(1e-9, unbatched),
                errors.load());
    (*es)->Shutdown();
  }
  return 0;
}
