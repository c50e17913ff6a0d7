// radarplace-server: EmbeddingService and/or MapService in one process.
//
//   radarplace-server --model-dir models/lite --data-dir /var/lib/radarplace
//   radarplace-server --services map --embedding-target embed:50051 --data-dir ...
//                     --listen 0.0.0.0:50052 --tokens-file tokens.txt --tls-cert ... --tls-key ...
//
// SIGTERM/SIGINT: stop accepting calls, let in-flight calls finish (--grace-s), exit 0.
#include <signal.h>

#include <cmath>
#include <cstdio>
#include <iostream>

#include "absl/strings/str_split.h"
#include "lib/common/arg_parser.h"
#include "lib/model/default_model.h"
#include "server/server.h"
#include "spdlog/sinks/stdout_color_sinks.h"
#include "spdlog/spdlog.h"

namespace {

using radarplace::ArgParser;
using radarplace::server::ServerOptions;

ArgParser MakeParser() {
  ArgParser p("radarplace-server",
              "Serves radar place recognition over gRPC: EmbeddingService (scans -> MC-dropout "
              "embedding families) and MapService (per-route teach runs and localization).");
  p.Option("listen", "HOST:PORT", "gRPC listen address (port 0 = any free port)", "127.0.0.1:50051")
      .Option("services", "LIST", "comma-separated: embedding, map", "embedding,map")
      .Option("model-dir", "DIR", "model folder written by `radarplace train` (default: the "
                                  "shipped model, $RADARPLACE_MODEL_DIR or models/default)")
      .Option("device", "DEV", "libtorch device: cpu or cuda", "cpu")
      .Option("torch-threads", "N", "intra-op threads per network call (0 = all cores)", "0")
      .Option("data-dir", "DIR", "where routes persist (required for the map service)")
      .Option("embedding-target", "HOST:PORT",
              "remote EmbeddingService for raw scans (default: the model in this process)")
      .Option("embedding-target-token", "TOKEN", "bearer token for --embedding-target")
      .Option("embedding-target-ca", "PEM", "root certificate: TLS to --embedding-target")
      .Option("threads", "N", "gRPC request threads (0 = gRPC's default)", "0")
      .Option("max-batch", "N", "images per network call (1 disables dynamic batching)", "16")
      .Option("max-queue-delay-us", "US", "longest a queued image waits for a batch to fill", "2000")
      .Option("max-queue", "N", "queued images beyond this are refused (RESOURCE_EXHAUSTED)", "512")
      .Option("embed-workers", "N", "threads running the network", "1")
      .Option("max-scans-per-request", "N", "scans per EmbedRequest", "64")
      .Option("max-message-bytes", "BYTES", "largest gRPC message (a polar scan is ~1.5 MB)",
              "8388608")
      .Option("localize-candidates", "K", "FAISS candidates (over the means) ordered by --rank-by", "50")
      .Option("rank-by", "ORDER",
              "candidate order: kl (the paper's KL divergence of the families) or cosine "
              "(of the means)", "kl")
      .Option("rerank-scan-context", "K",
              "re-rank each query's K nearest places with Scan Context of the polar scans "
              "(0 = off)", "10")
      .Option("rerank-scan-context-weight", "W",
              "a shortlisted place's distance x exp(W x its Scan Context distance)", "8")
      .Option("stream-accept-confidence", "C",
              "streams accept an estimate tracking with at least this confidence (0..1)", "0.9")
      .Flag("allow-plaintext", "serve without TLS on a non-loopback address (an encrypting "
                               "network in front; tokens otherwise travel in clear)")
      .Flag("no-stream-sequence", "streams answer scan by scan (no sequence filter)")
      .Flag("no-radar-odometry", "streams without odometry move the belief by timestamps only "
            "(no odometry estimated from consecutive scans)")
      .Option("route-index", "KIND",
              "route search structure: auto (flat, then hnsw from --approximate-above places), "
              "flat, hnsw or ivf", "auto")
      .Option("approximate-above", "N", "auto: routes of at least N places search with hnsw",
              "50000")
      .Option("hnsw-ef-search", "N", "hnsw: candidate list per search (recall vs time)", "128")
      .Option("ivf-nprobe", "N", "ivf: cells visited per search (recall vs time)", "24")
      .Flag("compact-families", "new routes store families projected by the model's "
                                "projection.bin (radarplace fit-projection), 8-bit variances")
      .Option("projection", "FILE", "the projection for --compact-families (default: "
                                    "<model-dir>/projection.bin)")
      .Option("max-kl", "X", "default acceptance limit on the best KL (0 = none)", "0")
      .Option("max-uncertainty", "X", "default limit on the query's mean variance (0 = none)", "0")
      .Option("calibration-exclusion-s", "S",
              "calibration ignores places this close in time to the held-out one", "10")
      .Option("tls-cert", "PEM", "server certificate chain (with --tls-key: TLS)")
      .Option("tls-key", "PEM", "server private key")
      .Option("tls-client-ca", "PEM", "mutual TLS: verify client certificates against this CA")
      .Option("cert-roles", "FILE", "client certificate common names to roles, one "
                                    "\"<common name> <vehicle|operator>\" per line")
      .Option("tokens-file", "FILE",
              "bearer tokens, one \"<token> <vehicle|operator> [name]\" per line; without it "
              "only loopback plaintext is allowed")
      .Option("metrics-address", "HOST:PORT", "Prometheus /metrics endpoint (empty = off)")
      .Option("log-level", "LEVEL", "trace, debug, info, warn, error", "info")
      .Option("grace-s", "S", "how long in-flight calls may finish after SIGTERM", "10");
  return p;
}

}  // namespace

int main(int argc, char** argv) {
  ArgParser parser = MakeParser();
  if (absl::Status s = parser.Parse(argc, argv); !s.ok()) {
    std::cerr << s.message() << "\n\n" << parser.Usage();
    return 2;
  }
  if (parser.help_requested()) {
    std::cout << parser.Usage();
    return 0;
  }
  auto level = spdlog::level::from_str(parser.Get("log-level"));
  if (level == spdlog::level::off && parser.Get("log-level") != "off") {
    return parser.UsageError("--log-level: expected trace, debug, info, warn, error or off, got " +
                parser.Get("log-level"));
  }
  spdlog::set_default_logger(spdlog::stderr_color_mt("radarplace"));  // stdout stays clean
  spdlog::set_level(level);
  spdlog::set_pattern("%Y-%m-%dT%H:%M:%S.%e %^%l%$ %v");

  ServerOptions o;
  o.listen_address = parser.Get("listen");
  o.embedding_service = false;
  o.map_service = false;
  for (absl::string_view service : absl::StrSplit(parser.Get("services"), ',', absl::SkipEmpty())) {
    if (service == "embedding") {
      o.embedding_service = true;
    } else if (service == "map") {
      o.map_service = true;
    } else {
      return parser.UsageError("--services: unknown service \"" + std::string(service) + "\" (embedding, map)");
    }
  }
  o.model_dir = parser.Has("model-dir") ? parser.Get("model-dir") : radarplace::model::DefaultModelDir();
  o.device = parser.Get("device");
  o.data_dir = parser.Get("data-dir");
  o.embedding_target = parser.Get("embedding-target");
  o.embedding_target_token = parser.Get("embedding-target-token");
  o.embedding_target_ca = parser.Get("embedding-target-ca");
  o.tls_cert_file = parser.Get("tls-cert");
  o.tls_key_file = parser.Get("tls-key");
  o.tokens_file = parser.Get("tokens-file");
  o.tls_client_ca_file = parser.Get("tls-client-ca");
  o.cert_roles_file = parser.Get("cert-roles");
  o.metrics_address = parser.Get("metrics-address");

  struct IntFlag {
    const char* name;
    int64_t* out64;
    int* out;
  };
  int64_t queue_delay = 0;
  const IntFlag ints[] = {
      {"torch-threads", nullptr, &o.torch_threads},
      {"threads", nullptr, &o.threads},
      {"max-batch", nullptr, &o.batching.max_batch},
      {"max-queue-delay-us", &queue_delay, nullptr},
      {"max-queue", nullptr, &o.batching.max_queue},
      {"embed-workers", nullptr, &o.batching.workers},
      {"max-scans-per-request", nullptr, &o.max_scans_per_request},
      {"max-message-bytes", nullptr, &o.max_message_bytes},
      {"localize-candidates", nullptr, &o.localize_candidates},
      {"rerank-scan-context", nullptr, &o.scan_context_rerank.candidates},
      {"approximate-above", &o.route_index.approximate_above, nullptr},
      {"hnsw-ef-search", nullptr, &o.route_index.approximate.hnsw_ef_search},
      {"ivf-nprobe", nullptr, &o.route_index.approximate.ivf_nprobe},
  };
  for (const IntFlag& flag : ints) {
    auto value = parser.GetInt(flag.name);
    if (!value.ok()) return parser.UsageError(value.status().message());
    if (flag.out64) *flag.out64 = *value;
    if (flag.out) *flag.out = static_cast<int>(*value);
  }
  o.batching.max_queue_delay_us = queue_delay;
  auto max_kl = parser.GetDouble("max-kl");
  auto max_uncertainty = parser.GetDouble("max-uncertainty");
  auto exclusion = parser.GetDouble("calibration-exclusion-s");
  auto grace = parser.GetDouble("grace-s");
  auto accept_confidence = parser.GetDouble("stream-accept-confidence");
  auto sc_weight = parser.GetDouble("rerank-scan-context-weight");
  for (const auto* v :
       {&max_kl, &max_uncertainty, &exclusion, &grace, &accept_confidence, &sc_weight}) {
    if (!v->ok()) return parser.UsageError(v->status().message());
  }
  if (o.scan_context_rerank.candidates < 0 || o.scan_context_rerank.candidates > 100) {
    return parser.UsageError("--rerank-scan-context: expected 0..100 places, got " +
                std::to_string(o.scan_context_rerank.candidates));
  }
  if (!(*sc_weight >= 0) || !std::isfinite(*sc_weight)) {
    return parser.UsageError("--rerank-scan-context-weight: expected a number >= 0");
  }
  o.scan_context_rerank.weight = *sc_weight;
  const std::string rank_by = parser.Get("rank-by");
  if (rank_by == "kl") {
    o.rank_by = radarplace::place::Rerank::kKl;
  } else if (rank_by == "cosine") {
    o.rank_by = radarplace::place::Rerank::kCosine;
  } else {
    return parser.UsageError("--rank-by: expected kl or cosine, got '" + rank_by + "'");
  }
  if (const std::string kind = parser.Get("route-index"); kind != "auto") {
    auto parsed = radarplace::place::ParseSearchKind(kind);
    if (!parsed.ok()) return parser.UsageError("--route-index: expected auto, flat, hnsw or ivf, got '" + kind + "'");
    o.route_index.forced = *parsed;
    o.route_index.approximate.kind = *parsed;
  }
  if (o.route_index.approximate.hnsw_ef_search < 1 || o.route_index.approximate.ivf_nprobe < 1 ||
      o.route_index.approximate_above < 1) {
    return parser.UsageError("--approximate-above, --hnsw-ef-search and --ivf-nprobe: expected >= 1");
  }
  if (auto s = radarplace::place::CheckSearchOptions(o.route_index.approximate); !s.ok()) {
    return parser.UsageError(std::string(s.message()));
  }
  o.compact_families = parser.GetBool("compact-families");
  o.projection_file = parser.Get("projection");
  if (!o.projection_file.empty() && !o.compact_families) {
    return parser.UsageError("--projection: only used with --compact-families");
  }
  o.stream_accept_confidence = *accept_confidence;
  o.stream_sequence = !parser.GetBool("no-stream-sequence");
  o.stream_radar_odometry = !parser.GetBool("no-radar-odometry");
  o.allow_plaintext = parser.GetBool("allow-plaintext");
  o.default_thresholds.max_kl = *max_kl;
  o.default_thresholds.max_uncertainty = *max_uncertainty;
  o.calibration_exclusion_us = static_cast<int64_t>(*exclusion * 1e6);

  // Signals are taken synchronously by this thread (sigwait), never by gRPC's threads.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

  auto server = radarplace::server::StartServer(std::move(o));
  if (!server.ok()) {
    spdlog::error("start failed: {}", std::string(server.status().message()));
    return 1;
  }
  int signal_number = 0;
  sigwait(&signals, &signal_number);
  spdlog::info("signal {}: graceful shutdown", signal_number == SIGTERM ? "SIGTERM" : "SIGINT");
  (*server)->Shutdown(absl::Milliseconds(static_cast<int64_t>(*grace * 1000)));
  return 0;
}
