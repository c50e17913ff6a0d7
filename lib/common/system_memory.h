// How much memory this process may use: the machine's physical memory, or less when a
// control group (a container's limit, a Kubernetes pod's) caps it. Used to size caches
// that should grow with the machine but never push it into swap or the OOM killer.
#pragma once

#include <cstddef>
#include <string>

namespace radarplace {

// min(physical memory, cgroup v2 memory.max, cgroup v1 memory.limit_in_bytes), in
// bytes; a limit file that is absent or says "max" does not count.
size_t UsableMemoryBytes();

// The same from given sources (for tests): physical bytes and the text of the cgroup
// limit files (empty when absent).
size_t UsableMemoryBytes(size_t physical_bytes, const std::string& cgroup_v2_max,
                         const std::string& cgroup_v1_limit);

}  // namespace radarplace
