// Subcommands of the `radarplace` tool register themselves here, one file each
// (cli/<name>_command.cc), so adding a command touches no shared file.
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace radarplace::cli {

struct Command {
  std::string name;
  std::string summary;
  // Receives the arguments after the command name; returns the process exit code
  // (0 ok, 1 runtime failure, 2 usage error).
  std::function<int(const std::vector<std::string>& args)> run;
};

std::vector<Command>& Commands();

struct CommandRegistrar {
  explicit CommandRegistrar(Command command) { Commands().push_back(std::move(command)); }
};

}  // namespace radarplace::cli

#define RADARPLACE_COMMAND(id, name, summary, fn) \
  static ::radarplace::cli::CommandRegistrar radarplace_command_##id({name, summary, fn})
