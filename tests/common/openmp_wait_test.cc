#include "lib/common/openmp_wait.h"

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "tests/common/scratch_dir.h"

namespace radarplace {
namespace {

// Runs RestartWithPassiveOpenMpWait in a child whose "executable" is a shell that writes
// the OMP_WAIT_POLICY it was started with to `out` (or "not restarted" when the call
// returned instead); `preset` is the child's value before the call (null: unset).
std::string PolicyTheRestartSees(const char* executable, const char* preset) {
  const std::string out = testing_util::ScratchDir("openmp-wait") + "/policy";
  const pid_t pid = fork();
  if (pid == 0) {
    if (preset == nullptr) {
      unsetenv("OMP_WAIT_POLICY");
    } else {
      setenv("OMP_WAIT_POLICY", preset, 1);
    }
    const std::string script = "printf %s \"$OMP_WAIT_POLICY\" > '" + out + "'";
    char* argv[] = {const_cast<char*>("sh"), const_cast<char*>("-c"), const_cast<char*>(script.c_str()),
                    nullptr};
    RestartWithPassiveOpenMpWait(executable, argv);
    const char* now = std::getenv("OMP_WAIT_POLICY");
    std::ofstream(out) << "not restarted, policy " << (now == nullptr ? "unset" : now);
    _exit(0);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  std::ifstream in(out);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

TEST(OpenMpWaitTest, AnUnsetPolicyRestartsThePassive) {
  EXPECT_EQ(PolicyTheRestartSees("/bin/sh", nullptr), "PASSIVE");
}

TEST(OpenMpWaitTest, APolicyTheUserSetIsKept) {
  EXPECT_EQ(PolicyTheRestartSees("/bin/sh", "ACTIVE"), "not restarted, policy ACTIVE");
}

TEST(OpenMpWaitTest, AFailedExecCarriesOnWithTheDefault) {
  EXPECT_EQ(PolicyTheRestartSees("/nonexistent/radarplace", nullptr), "not restarted, policy unset");
}

}  // namespace
}  // namespace radarplace
