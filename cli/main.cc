// radarplace: the offline tool (data, simulation, training, evaluation).
// Each subcommand lives in its own cli/<name>_command.cc and registers itself.
#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include "cli/command.h"
#include "lib/common/openmp_wait.h"

namespace radarplace::cli {
std::vector<Command>& Commands() {
  static std::vector<Command> commands;
  return commands;
}
}  // namespace radarplace::cli

namespace {
void PrintUsage() {
  auto commands = radarplace::cli::Commands();
  std::sort(commands.begin(), commands.end(),
            [](const auto& a, const auto& b) { return a.name < b.name; });
  std::fprintf(stderr, "usage: radarplace <command> [options]   (radarplace <command> --help)\n\n"
                       "Radar place recognition: data, simulation, training and evaluation.\n\n"
                       "commands:\n");
  for (const auto& c : commands) std::fprintf(stderr, "  %-10s %s\n", c.name.c_str(), c.summary.c_str());
}
}  // namespace

int main(int argc, char** argv) {
  // Every command is CPU-bound libtorch work beside threads of its own (loaders, search);
  // see openmp_wait.h for what spinning OpenMP workers cost on a small machine.
  radarplace::RestartWithPassiveOpenMpWait("/proc/self/exe", argv);
  if (argc < 2 || std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h" ||
      std::string(argv[1]) == "help") {
    PrintUsage();
    return argc < 2 ? 2 : 0;
  }
  const std::string name = argv[1];
  for (const auto& c : radarplace::cli::Commands()) {
    if (c.name == name) return c.run(std::vector<std::string>(argv + 2, argv + argc));
  }
  std::fprintf(stderr, "radarplace: unknown command '%s'\n\n", name.c_str());
  PrintUsage();
  return 2;
}
