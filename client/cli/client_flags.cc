#include "client/cli/client_flags.h"

#include <cstdio>
#include <cstdlib>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"

namespace radarplace::client::cli {

namespace {
std::string Env(const char* name, const std::string& fallback) {
  const char* value = std::getenv(name);
  return value && *value ? value : fallback;
}
}  // namespace

void AddConnectionFlags(ArgParser& parser) {
  parser
      .Option("target", "HOST:PORT[,...]",
              "map server(s); several comma-separated targets are shards, each route lives on one",
              Env("RADARPLACE_TARGET", "127.0.0.1:50051"))
      .Option("placement", "FILE", "placement file pinning routes to shards ('route target' lines)")
      .Option("replicas", "R", "shards each route lives on (uploads go to all, reads to one)",
              Env("RADARPLACE_REPLICAS", "1"))
      .Option("embedding-target", "HOST:PORT",
              "EmbeddingService for GetModelInfo (default: the first --target)")
      .Option("tls-ca", "PEM", "root certificate(s) of a TLS server; without it: plaintext")
      .Option("tls-cert", "PEM", "this client's certificate, for a server that verifies "
                                 "client certificates (with --tls-key and --tls-ca)")
      .Option("tls-key", "PEM", "this client's private key (with --tls-cert)")
      .Option("token", "TOKEN", "bearer token (or set RADARPLACE_TOKEN)",
              Env("RADARPLACE_TOKEN", ""))
      .Option("token-file", "FILE", "read the bearer token from FILE (first line)")
      .Option("deadline", "S", "deadline of each call, seconds", "10")
      .Option("retries", "N", "attempts per call on UNAVAILABLE, with exponential backoff", "5");
}

void AddPreparationFlag(ArgParser& parser, const std::string& default_value) {
  parser.Option("prepare", "MODE",
                "what a scan is sent as: polar (whole sweep), crop (polar cut to the bins the "
                "model reads), cartesian (the model's input image, 8-bit)",
                default_value)
      .Flag("no-scan-context",
            "with --prepare cartesian: leave the Scan Context descriptor off each image "
            "(4.8 kB less per scan; the map service then ranks by the network alone)");
}

absl::StatusOr<ClientOptions> ClientOptionsFromFlags(const ArgParser& parser) {
  ClientOptions options;
  for (absl::string_view t : absl::StrSplit(parser.Get("target"), ',', absl::SkipWhitespace())) {
    options.map_targets.emplace_back(absl::StripAsciiWhitespace(t));
  }
  if (options.map_targets.empty()) return absl::InvalidArgumentError("--target: no target given");
  options.placement_path = parser.Get("placement");
  auto replicas = parser.GetInt("replicas");
  if (!replicas.ok() || *replicas < 1 ||
      *replicas > static_cast<int64_t>(options.map_targets.size())) {
    return absl::InvalidArgumentError(absl::StrCat("--replicas: expected 1..",
                                                   options.map_targets.size(),
                                                   " (the number of --target shards), got '",
                                                   parser.Get("replicas"), "'"));
  }
  options.replication = static_cast<int>(*replicas);
  options.embedding_target = parser.Get("embedding-target");
  if (!parser.Get("tls-ca").empty()) {
    auto pem = ReadSmallFile(parser.Get("tls-ca"));
    if (!pem.ok()) return absl::InvalidArgumentError(absl::StrCat("--tls-ca: ", pem.status().message()));
    options.connection.tls_root_cert_pem = *pem;
  }
  if (parser.Get("tls-cert").empty() != parser.Get("tls-key").empty()) {
    return absl::InvalidArgumentError("--tls-cert and --tls-key: give both or neither");
  }
  if (!parser.Get("tls-cert").empty()) {
    if (options.connection.tls_root_cert_pem.empty()) {
      return absl::InvalidArgumentError("--tls-cert: a client certificate needs TLS (--tls-ca)");
    }
    auto cert = ReadSmallFile(parser.Get("tls-cert"));
    if (!cert.ok()) return absl::InvalidArgumentError(absl::StrCat("--tls-cert: ", cert.status().message()));
    auto key = ReadSmallFile(parser.Get("tls-key"));
    if (!key.ok()) return absl::InvalidArgumentError(absl::StrCat("--tls-key: ", key.status().message()));
    options.connection.tls_client_cert_pem = *cert;
    options.connection.tls_client_key_pem = *key;
  }
  options.connection.token = parser.Get("token");
  if (!parser.Get("token-file").empty()) {
    auto token = ReadSmallFile(parser.Get("token-file"));
    if (!token.ok()) {
      return absl::InvalidArgumentError(absl::StrCat("--token-file: ", token.status().message()));
    }
    std::vector<std::string> lines = absl::StrSplit(*token, '\n');
    options.connection.token = std::string(absl::StripAsciiWhitespace(lines.front()));
    if (options.connection.token.empty()) {
      return absl::InvalidArgumentError(
          absl::StrCat("--token-file: ", parser.Get("token-file"), ": first line is empty"));
    }
  }
  auto deadline = parser.GetDouble("deadline");
  if (!deadline.ok() || *deadline < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("--deadline: expected seconds >= 0, got '", parser.Get("deadline"), "'"));
  }
  options.connection.deadline_s = *deadline;
  auto retries = parser.GetInt("retries");
  if (!retries.ok() || *retries < 1 || *retries > 100) {
    return absl::InvalidArgumentError(
        absl::StrCat("--retries: expected 1..100 attempts, got '", parser.Get("retries"), "'"));
  }
  options.connection.retry.max_attempts = static_cast<int>(*retries);
  return options;
}

absl::StatusOr<std::unique_ptr<RadarplaceClient>> ClientFromFlags(const ArgParser& parser) {
  auto options = ClientOptionsFromFlags(parser);
  if (!options.ok()) return options.status();
  return RadarplaceClient::Create(*options);
}

absl::StatusOr<std::unique_ptr<ScanPreparer>> PreparerFromFlags(const ArgParser& parser,
                                                                const RadarplaceClient& client) {
  auto preparation = ParsePreparation(parser.Get("prepare"));
  if (!preparation.ok()) return preparation.status();
  if (parser.GetBool("no-scan-context") && *preparation != Preparation::kCartesian) {
    return absl::InvalidArgumentError(absl::StrCat(
        "--no-scan-context: only with --prepare cartesian (got --prepare ", parser.Get("prepare"),
        "; the embedding service describes polar scans itself)"));
  }
  if (*preparation == Preparation::kPolar) {
    return std::make_unique<ScanPreparer>(Preparation::kPolar, v1::ModelInfo());
  }
  auto info = client.GetModelInfo();
  if (!info.ok()) {
    if (info.status().code() == absl::StatusCode::kUnimplemented &&
        *preparation == Preparation::kCropped) {
      std::fprintf(stderr,
                   "radarplace-client: %s serves no EmbeddingService, so the model's geometry is "
                   "unknown; sending whole polar scans (use --embedding-target to crop)\n",
                   client.shards().shards().front().c_str());
      return std::make_unique<ScanPreparer>(Preparation::kPolar, v1::ModelInfo());
    }
    return info.status();
  }
  return std::make_unique<ScanPreparer>(*preparation, *info, !parser.GetBool("no-scan-context"));
}

std::string Explain(const absl::Status& status) {
  std::string text(status.message());
  switch (status.code()) {
    case absl::StatusCode::kUnavailable:
      return absl::StrCat("server unreachable (UNAVAILABLE): ", text,
                          "\n  hint: is radarplace-server running and listening at --target? "
                          "A TLS server needs --tls-ca.");
    case absl::StatusCode::kUnauthenticated:
      return absl::StrCat("not authenticated (UNAUTHENTICATED): ", text,
                          "\n  hint: pass a token the server knows with --token or --token-file.");
    case absl::StatusCode::kPermissionDenied:
      return absl::StrCat("permission denied (PERMISSION_DENIED): ", text,
                          "\n  hint: uploads and deletes need an operator token.");
    case absl::StatusCode::kNotFound:
      return absl::StrCat("not found (NOT_FOUND): ", text,
                          "\n  hint: `radarplace-client routes list` shows the routes that exist.");
    case absl::StatusCode::kDeadlineExceeded:
      return absl::StrCat("no answer in time (DEADLINE_EXCEEDED): ", text,
                          "\n  hint: raise --deadline, or check the server's load.");
    default:
      return absl::StrCat(absl::StatusCodeToString(status.code()), ": ", text);
  }
}

int HandleParse(ArgParser& parser, const absl::Status& parsed) {
  if (!parsed.ok()) {
    std::fprintf(stderr, "%s\n", std::string(parsed.message()).c_str());
    return 2;
  }
  if (parser.help_requested()) {
    std::printf("%s", parser.Usage().c_str());
    return 0;
  }
  return -1;
}

int Fail(const absl::Status& status) {
  std::fprintf(stderr, "radarplace-client: %s\n", Explain(status).c_str());
  return 1;
}

}  // namespace radarplace::client::cli
