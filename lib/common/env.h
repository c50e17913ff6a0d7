// The file system as the project's durable writers see it: one seam (an Env, in
// LevelDB's sense) through which the route store, model folders and their projection
// read, write atomically, sync, rename, list and remove. Env::Default() is POSIX;
// tests pass a FaultInjectingEnv (fault_injecting_env.h) to fail a chosen write, fsync
// or rename and check that what the writer promises still holds.
//
// Errors name the operation, the path and the errno text; NOT_FOUND for a missing file
// or folder, RESOURCE_EXHAUSTED for a full disk (ENOSPC), PERMISSION_DENIED for an
// unwritable place, INTERNAL otherwise.
// Thread-safe: the default Env keeps no state.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace radarplace {

struct DirEntry {
  std::string name;
  bool is_directory = false;
};

class Env {
 public:
  virtual ~Env() = default;
  // The process's POSIX file system (never deleted), or the Env a test put in its
  // place with ScopedDefaultEnv (fault_injecting_env.h).
  static Env* Default();
  // Makes Default() return `env` (nullptr: the POSIX one again); returns the previous
  // override. For tests of writers that take no Env of their own (projections, route
  // images, model folders, figures); never called in service.
  static Env* SetDefaultForTesting(Env* env);

  virtual absl::Status ReadFile(const std::string& path, std::string* bytes) = 0;
  // Creates or truncates `path` and writes `bytes`; with `sync`, fsyncs it before close.
  virtual absl::Status WriteFile(const std::string& path, std::string_view bytes, bool sync) = 0;
  // fsync of an existing file or folder (a folder: its entries are durable).
  virtual absl::Status SyncPath(const std::string& path) = 0;
  // rename(2): atomic replacement of `to` when both are on one file system.
  virtual absl::Status Rename(const std::string& from, const std::string& to) = 0;
  // Removes a file or a whole folder; OK when it does not exist.
  virtual absl::Status RemoveAll(const std::string& path) = 0;
  // mkdir -p.
  virtual absl::Status CreateDirs(const std::string& path) = 0;
  // The entries of a folder (not "." or ".."), in no particular order.
  virtual absl::StatusOr<std::vector<DirEntry>> ListDir(const std::string& path) = 0;
  virtual bool IsDirectory(const std::string& path) = 0;
  // Whether `path` is a regular file (following links); false when it cannot be told.
  virtual bool IsFile(const std::string& path) = 0;

  // Writes "<path>.tmp.<pid>.<n>" with sync, renames it over `path`, syncs the parent folder:
  // readers see the old content or the new, never a torn file. A failure before the
  // rename removes the temporary file; `renamed` (optional) says whether the rename
  // happened, i.e. whether `path` may already hold the new content.
  absl::Status WriteFileAtomically(const std::string& path, std::string_view bytes,
                                   bool* renamed = nullptr);
};

}  // namespace radarplace
