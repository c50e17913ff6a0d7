// radarplace-client: what vehicles and operators run against radarplace servers.
#include <cstdio>
#include <string>
#include <vector>

#include "client/cli/commands.h"

namespace {

struct Entry {
  const char* name;
  const char* summary;
  int (*run)(const std::vector<std::string>&);
};

constexpr Entry kCommands[] = {
    {"teach", "upload a foray as a teach run of a route", radarplace::client::cli::RunTeach},
    {"localize", "localize every scan of a foray against a route; Recall@1 with ground truth",
     radarplace::client::cli::RunLocalize},
    {"routes", "list, show or delete routes (list gathers every shard)",
     radarplace::client::cli::RunRoutes},
    {"loadtest", "bounded LocalizeScan load test: throughput, latency percentiles, errors",
     radarplace::client::cli::RunLoadTest},
};

void PrintUsage(FILE* out) {
  std::fprintf(out,
               "usage: radarplace-client <command> [options]   (radarplace-client <command> --help)\n\n"
               "Talks to radarplace-server: teach routes, localize scans, manage routes, load-test.\n"
               "Every command takes --target HOST:PORT[,HOST:PORT...] (shards), --tls-ca, --token.\n\n"
               "commands:\n");
  for (const auto& c : kCommands) std::fprintf(out, "  %-10s %s\n", c.name, c.summary);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    PrintUsage(stderr);
    return 2;
  }
  const std::string name = argv[1];
  if (name == "--help" || name == "-h" || name == "help") {
    PrintUsage(stdout);
    return 0;
  }
  for (const auto& c : kCommands) {
    if (name == c.name) return c.run(std::vector<std::string>(argv + 2, argv + argc));
  }
  std::fprintf(stderr, "radarplace-client: unknown command '%s'\n\n", name.c_str());
  PrintUsage(stderr);
  return 2;
}
