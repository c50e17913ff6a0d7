// An Env that passes every call to another (normally Env::Default()) but can be told to
// fail one: the Nth write, fsync or rename from now, as EIO, as a full disk (ENOSPC),
// or, for a write, as a short write that leaves a truncated file behind before failing
// (what a crash or a full disk mid-write leaves). Counts every operation, so a test can
// first run a writer clean to learn how many of each it does, then fail each in turn.
//
// Thread-safe: counters and the armed fault are guarded by a mutex.
#pragma once

#include <cstdint>
#include <mutex>
#include <string>

#include "lib/common/env.h"

namespace radarplace {

class FaultInjectingEnv final : public Env {
 public:
  enum class Op { kWrite, kSync, kRename };
  enum class Fault { kIoError, kNoSpace, kShortWrite };

  explicit FaultInjectingEnv(Env* base = Env::Default()) : base_(base) {}

  // Fails the `nth` (1-based) operation of kind `op` counted from this call; only one
  // fault is armed at a time. kShortWrite applies to writes only (others: kIoError).
  void FailNth(Op op, int nth, Fault fault = Fault::kIoError);
  void Disarm();
  // Operations of each kind since construction (or ResetCounts), failed ones included.
  int count(Op op) const;
  void ResetCounts();
  // Whether the armed fault has fired.
  bool fired() const;
  // The paths of the operations, in order (for a test's failure message).
  std::string trace() const;

  absl::Status ReadFile(const std::string& path, std::string* bytes) override {
    return base_->ReadFile(path, bytes);
  }
  absl::Status WriteFile(const std::string& path, std::string_view bytes, bool sync) override;
  absl::Status SyncPath(const std::string& path) override;
  absl::Status Rename(const std::string& from, const std::string& to) override;
  absl::Status RemoveAll(const std::string& path) override { return base_->RemoveAll(path); }
  absl::Status CreateDirs(const std::string& path) override { return base_->CreateDirs(path); }
  absl::StatusOr<std::vector<DirEntry>> ListDir(const std::string& path) override {
    return base_->ListDir(path);
  }
  bool IsDirectory(const std::string& path) override { return base_->IsDirectory(path); }
  bool IsFile(const std::string& path) override { return base_->IsFile(path); }

 private:
  // Counts an operation; returns the fault to inject now, if any.
  bool Count(Op op, const std::string& path, Fault* fault);
  absl::Status Injected(Fault fault, const char* what, const std::string& path) const;

  Env* base_;
  mutable std::mutex mutex_;
  int counts_[3] = {0, 0, 0};
  bool armed_ = false;
  bool fired_ = false;
  Op armed_op_ = Op::kWrite;
  int armed_at_ = 0;  // the count of armed_op_ at which to fail
  Fault armed_fault_ = Fault::kIoError;
  std::string trace_;
};

// While alive, Env::Default() is `env`: writers without an Env parameter go through it.
// Construct the FaultInjectingEnv first (its base is the POSIX Env), then this.
class ScopedDefaultEnv {
 public:
  explicit ScopedDefaultEnv(Env* env) : previous_(Env::SetDefaultForTesting(env)) {}
  ~ScopedDefaultEnv() { Env::SetDefaultForTesting(previous_); }
  ScopedDefaultEnv(const ScopedDefaultEnv&) = delete;
  ScopedDefaultEnv& operator=(const ScopedDefaultEnv&) = delete;

 private:
  Env* previous_;
};

}  // namespace radarplace
