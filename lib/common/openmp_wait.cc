#include "lib/common/openmp_wait.h"

#include <unistd.h>

#include <cstdlib>

namespace radarplace {

void RestartWithPassiveOpenMpWait(const char* executable, char** argv) {
  if (std::getenv("OMP_WAIT_POLICY") != nullptr) return;
  if (setenv("OMP_WAIT_POLICY", "PASSIVE", 1) != 0) return;
  execv(executable, argv);
  // Only reached when the exec failed: carry on as we are, without claiming the policy.
  unsetenv("OMP_WAIT_POLICY");
}

}  // namespace radarplace
