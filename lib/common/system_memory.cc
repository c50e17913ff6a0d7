#include "lib/common/system_memory.h"

#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace radarplace {
namespace {

std::string ReadSmallFile(const char* path) {
  std::ifstream in(path);
  if (!in) return "";
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// A limit file's number; 0 when absent, "max" or not a number.
size_t ParseLimit(const std::string& text) {
  const char* begin = text.c_str();
  char* end = nullptr;
  const unsigned long long value = std::strtoull(begin, &end, 10);
  if (end == begin) return 0;
  return static_cast<size_t>(value);
}

}  // namespace

size_t UsableMemoryBytes(size_t physical_bytes, const std::string& cgroup_v2_max,
                         const std::string& cgroup_v1_limit) {
  size_t usable = physical_bytes;
  for (const std::string* text : {&cgroup_v2_max, &cgroup_v1_limit}) {
    const size_t limit = ParseLimit(*text);
    // cgroup v1 reports "no limit" as a huge number near 2^63: min() ignores it.
    if (limit > 0) usable = usable == 0 ? limit : std::min(usable, limit);
  }
  return usable;
}

size_t UsableMemoryBytes() {
  const long pages = sysconf(_SC_PHYS_PAGES);
  const long page_size = sysconf(_SC_PAGESIZE);
  const size_t physical =
      pages > 0 && page_size > 0 ? static_cast<size_t>(pages) * static_cast<size_t>(page_size) : 0;
  return UsableMemoryBytes(physical, ReadSmallFile("/sys/fs/cgroup/memory.max"),
                           ReadSmallFile("/sys/fs/cgroup/memory/memory.limit_in_bytes"));
}

}  // namespace radarplace
