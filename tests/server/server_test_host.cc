// An in-process server with the fake embedder for tests written in other languages:
// prints "PORT <n>" once serving, then serves until its stdin closes (or SIGTERM).
//   server_test_host [--data-dir DIR] [--tokens-file FILE]
#include <unistd.h>

#include <cstdio>
#include <iostream>
#include <string>

#include "lib/common/arg_parser.h"
#include "server/server.h"
#include "server/testing/fake_embedder.h"
#include "spdlog/sinks/stdout_color_sinks.h"
#include "spdlog/spdlog.h"

int main(int argc, char** argv) {
  radarplace::ArgParser parser("server_test_host", "fake-model radarplace server for client tests");
  parser.Option("data-dir", "DIR", "route storage (default: a fresh temp dir)")
      .Option("tokens-file", "FILE", "bearer tokens")
      .Option("log-level", "LEVEL", "spdlog level", "warn");
  if (absl::Status s = parser.Parse(argc, argv); !s.ok() || parser.help_requested()) {
    std::cerr << s.message() << "\n" << parser.Usage();
    return s.ok() ? 0 : 2;
  }
  spdlog::set_default_logger(spdlog::stderr_color_mt("radarplace"));  // stdout stays clean
  spdlog::set_level(spdlog::level::from_str(parser.Get("log-level")));
  radarplace::server::ServerOptions options;
  options.embedder = std::make_shared<radarplace::server::testing::FakeEmbedder>();
  std::string data_dir = parser.Get("data-dir");
  if (data_dir.empty()) {
    char pattern[] = "/tmp/radarplace-host-XXXXXX";
    if (mkdtemp(pattern) == nullptr) return 1;
    data_dir = pattern;
  }
  options.data_dir = data_dir;
  options.tokens_file = parser.Get("tokens-file");
  options.calibration_exclusion_us = 2'500'000;
  auto server = radarplace::server::StartServer(options);
  if (!server.ok()) {
    std::cerr << server.status() << "\n";
    return 1;
  }
  std::printf("PORT %d\n", (*server)->port());
  std::fflush(stdout);
  char buffer[256];
  while (::read(STDIN_FILENO, buffer, sizeof(buffer)) > 0) {
  }
  (*server)->Shutdown();
  return 0;
}
