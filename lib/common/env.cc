#include "lib/common/env.h"

#include <dirent.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <system_error>

#include "absl/strings/str_cat.h"

namespace radarplace {

namespace {

absl::Status FromErrno(int err, const std::string& what, const std::string& path) {
  const std::string message = absl::StrCat(what, " ", path, ": ", std::strerror(err));
  if (err == ENOENT) return absl::NotFoundError(message);
  if (err == ENOSPC || err == EDQUOT) return absl::ResourceExhaustedError(message);
  if (err == EACCES || err == EPERM || err == EROFS) return absl::PermissionDeniedError(message);
  return absl::InternalError(message);
}

class PosixEnv final : public Env {
 public:
  absl::Status ReadFile(const std::string& path, std::string* bytes) override {
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) return FromErrno(errno, "open", path);
    bytes->clear();
    char buffer[1 << 16];
    while (true) {
      const ssize_t n = ::read(fd, buffer, sizeof(buffer));
      if (n == 0) break;
      if (n < 0) {
        if (errno == EINTR) continue;
        const int err = errno;
        ::close(fd);
        return FromErrno(err, "read", path);
      }
      bytes->append(buffer, static_cast<size_t>(n));
    }
    ::close(fd);
    return absl::OkStatus();
  }

  absl::Status WriteFile(const std::string& path, std::string_view bytes, bool sync) override {
    const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) return FromErrno(errno, "create", path);
    size_t done = 0;
    while (done < bytes.size()) {
      const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
      if (n < 0) {
        if (errno == EINTR) continue;
        const int err = errno;
        ::close(fd);
        return FromErrno(err, "write", path);
      }
      done += static_cast<size_t>(n);
    }
    if (sync && ::fsync(fd) != 0) {
      const int err = errno;
      ::close(fd);
      return FromErrno(err, "fsync", path);
    }
    if (::close(fd) != 0) return FromErrno(errno, "close", path);
    return absl::OkStatus();
  }

  absl::Status SyncPath(const std::string& path) override {
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) return FromErrno(errno, "open", path);
    const int rc = ::fsync(fd);
    const int err = errno;
    ::close(fd);
    if (rc != 0) return FromErrno(err, "fsync", path);
    return absl::OkStatus();
  }

  absl::Status Rename(const std::string& from, const std::string& to) override {
    if (std::rename(from.c_str(), to.c_str()) != 0) {
      return FromErrno(errno, "rename " + from + " to", to);
    }
    return absl::OkStatus();
  }

  absl::Status RemoveAll(const std::string& path) override {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
    if (ec) return FromErrno(ec.value(), "remove", path);
    return absl::OkStatus();
  }

  absl::Status CreateDirs(const std::string& path) override {
    std::error_code ec;
    std::filesystem::create_directories(path, ec);
    if (ec) return FromErrno(ec.value(), "mkdir", path);
    return absl::OkStatus();
  }

  absl::StatusOr<std::vector<DirEntry>> ListDir(const std::string& path) override {
    std::error_code ec;
    std::vector<DirEntry> out;
    for (const auto& entry : std::filesystem::directory_iterator(path, ec)) {
      std::error_code kind;
      out.push_back({entry.path().filename().string(), entry.is_directory(kind)});
    }
    if (ec) return FromErrno(ec.value(), "list", path);
    return out;
  }

  bool IsDirectory(const std::string& path) override {
    std::error_code ec;
    return std::filesystem::is_directory(path, ec);
  }

  bool IsFile(const std::string& path) override {
    std::error_code ec;
    return std::filesystem::is_regular_file(path, ec);
  }
};

std::atomic<Env*> default_override{nullptr};

}  // namespace

Env* Env::Default() {
  if (Env* e = default_override.load(std::memory_order_acquire)) return e;
  static PosixEnv* env = new PosixEnv();
  return env;
}

Env* Env::SetDefaultForTesting(Env* env) {
  return default_override.exchange(env, std::memory_order_acq_rel);
}

absl::Status Env::WriteFileAtomically(const std::string& path, std::string_view bytes,
                                      bool* renamed) {
  if (renamed != nullptr) *renamed = false;
  // Unique per process and call, in the target folder so the rename stays atomic and
  // two writers of one path never share a temporary file.
  static std::atomic<uint64_t> counter{0};
  const std::string temp = absl::StrCat(path, ".tmp.", ::getpid(), ".",
                                        counter.fetch_add(1, std::memory_order_relaxed));
  if (absl::Status s = WriteFile(temp, bytes, /*sync=*/true); !s.ok()) {
    RemoveAll(temp).IgnoreError();
    return s;
  }
  if (absl::Status s = Rename(temp, path); !s.ok()) {
    RemoveAll(temp).IgnoreError();
    return s;
  }
  if (renamed != nullptr) *renamed = true;
  std::string parent = std::filesystem::path(path).parent_path().string();
  return SyncPath(parent.empty() ? "." : parent);
}

}  // namespace radarplace
