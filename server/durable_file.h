// Crash-safe file writes for the route store: data reaches the disk (fsync) before a
// rename makes it visible, and the directory entry itself is fsync'd after.
//
// Thread-safe (pure functions over the file system); callers serialise writers per path.
#pragma once

#include <string>

#include "absl/status/status.h"

namespace radarplace::server {

// fsync()s an existing file or directory. Errors name the path and errno text.
absl::Status FsyncPath(const std::string& path);
// Writes `bytes` to `path` and fsyncs it (no rename).
absl::Status WriteFileSynced(const std::string& path, const std::string& bytes);
// Writes to "<path>.tmp", fsyncs, renames over `path`, fsyncs the parent directory:
// readers see the old or the new content, never a torn file.
absl::Status WriteFileAtomically(const std::string& path, const std::string& bytes);
// Reads a whole file. NOT_FOUND when absent.
absl::Status ReadFile(const std::string& path, std::string* bytes);

}  // namespace radarplace::server
