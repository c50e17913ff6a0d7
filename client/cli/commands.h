// The radarplace-client subcommands; each receives the arguments after its name and
// returns the exit code (0 ok, 1 runtime failure, 2 usage error).
#pragma once

#include <string>
#include <vector>

namespace radarplace::client::cli {

int RunTeach(const std::vector<std::string>& args);
int RunLocalize(const std::vector<std::string>& args);
int RunRoutes(const std::vector<std::string>& args);
int RunLoadTest(const std::vector<std::string>& args);

}  // namespace radarplace::client::cli
