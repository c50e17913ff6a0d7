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
  // Connection flags may come before the command ("radarplace-client --target X teach
  // ..."); they are handed to the command after its own arguments. Every such flag
  // takes a value, as --name value or --name=value.
  std::vector<std::string> global;
  int i = 1;
  while (i < argc && std::string(argv[i]).rfind("--", 0) == 0 && std::string(argv[i]) != "--help") {
    const std::string flag = argv[i++];
    global.push_back(flag);
    if (flag.find('=') == std::string::npos && i < argc) global.push_back(argv[i++]);
  }
  if (i >= argc) {
    PrintUsage(stderr);
    return 2;
  }
  const std::string name = argv[i];
  if (name == "--help" || name == "-h" || name == "help") {
    PrintUsage(stdout);
    return 0;
  }
  for (const auto& c : kCommands) {
    if (name == c.name) {
      std::vector<std::string> args(argv + i + 1, argv + argc);
      // Appended, so `routes` still finds its action word first.
      args.insert(args.end(), global.begin(), global.end());
      return c.run(args);
    }
  }
  std::fprintf(stderr, "radarplace-client: unknown command '%s'\n\n", name.c_str());
  PrintUsage(stderr);
  return 2;
}
