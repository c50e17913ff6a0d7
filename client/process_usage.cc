#include "client/process_usage.h"

#include <unistd.h>

#include <fstream>
#include <sstream>
#include <string>

#include "absl/strings/str_cat.h"

namespace radarplace::client {

absl::StatusOr<ProcessUsage> ReadProcessUsage(int64_t pid) {
  const std::string stat_path = absl::StrCat("/proc/", pid, "/stat");
  std::ifstream stat(stat_path);
  std::string line;
  if (!stat || !std::getline(stat, line)) {
    return absl::NotFoundError(absl::StrCat(stat_path, ": cannot read (is process ", pid,
                                            " running on this machine?)"));
  }
  // Fields after the command name, which is parenthesised and may contain spaces.
  const size_t close = line.rfind(')');
  if (close == std::string::npos) return absl::DataLossError(absl::StrCat(stat_path, ": malformed"));
  std::istringstream fields(line.substr(close + 2));
  std::string f;
  uint64_t utime = 0, stime = 0, rss_pages = 0;
  int threads = 0;
  // Field 3 (state) is the first here; utime/stime are fields 14/15, threads 20, rss 24.
  for (int field = 3; field <= 24 && fields >> f; ++field) {
    if (field == 14) utime = std::stoull(f);
    if (field == 15) stime = std::stoull(f);
    if (field == 20) threads = std::stoi(f);
    if (field == 24) rss_pages = std::stoull(f);
  }
  const double ticks = static_cast<double>(sysconf(_SC_CLK_TCK));
  ProcessUsage u;
  u.cpu_s = (utime + stime) / ticks;
  u.rss_bytes = rss_pages * static_cast<uint64_t>(sysconf(_SC_PAGESIZE));
  u.threads = threads;
  return u;
}

}  // namespace radarplace::client
