#include "lib/common/fault_injecting_env.h"

#include "absl/strings/str_cat.h"

namespace radarplace {

namespace {
const char* OpName(FaultInjectingEnv::Op op) {
  switch (op) {
    case FaultInjectingEnv::Op::kWrite:
      return "write";
    case FaultInjectingEnv::Op::kSync:
      return "fsync";
    case FaultInjectingEnv::Op::kRename:
      return "rename";
  }
  return "?";
}
}  // namespace

void FaultInjectingEnv::FailNth(Op op, int nth, Fault fault) {
  std::lock_guard<std::mutex> lock(mutex_);
  armed_ = true;
  fired_ = false;
  armed_op_ = op;
  armed_at_ = counts_[static_cast<int>(op)] + nth;
  armed_fault_ = fault;
}

void FaultInjectingEnv::Disarm() {
  std::lock_guard<std::mutex> lock(mutex_);
  armed_ = false;
}

int FaultInjectingEnv::count(Op op) const {
  std::lock_guard<std::mutex> lock(mutex_);
  return counts_[static_cast<int>(op)];
}

void FaultInjectingEnv::ResetCounts() {
  std::lock_guard<std::mutex> lock(mutex_);
  counts_[0] = counts_[1] = counts_[2] = 0;
  trace_.clear();
}

bool FaultInjectingEnv::fired() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return fired_;
}

std::string FaultInjectingEnv::trace() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return trace_;
}

bool FaultInjectingEnv::Count(Op op, const std::string& path, Fault* fault) {
  std::lock_guard<std::mutex> lock(mutex_);
  const int n = ++counts_[static_cast<int>(op)];
  absl::StrAppend(&trace_, OpName(op), " ", path, "\n");
  if (!armed_ || op != armed_op_ || n != armed_at_) return false;
  armed_ = false;
  fired_ = true;
  *fault = armed_fault_;
  return true;
}

absl::Status FaultInjectingEnv::Injected(Fault fault, const char* what,
                                         const std::string& path) const {
  const std::string message = absl::StrCat(what, " ", path, ": injected ",
                                           fault == Fault::kNoSpace ? "ENOSPC" : "EIO");
  if (fault == Fault::kNoSpace) return absl::ResourceExhaustedError(message);
  return absl::InternalError(message);
}

absl::Status FaultInjectingEnv::WriteFile(const std::string& path, std::string_view bytes,
                                          bool sync) {
  Fault fault;
  if (!Count(Op::kWrite, path, &fault)) {
    if (absl::Status s = base_->WriteFile(path, bytes, /*sync=*/false); !s.ok()) return s;
    return sync ? SyncPath(path) : absl::OkStatus();  // the file's fsync counts as one
  }
  if (fault == Fault::kShortWrite) {
    // Half the bytes reach the file, then the write fails.
    base_->WriteFile(path, bytes.substr(0, bytes.size() / 2), false).IgnoreError();
    return Injected(Fault::kIoError, "short write", path);
  }
  return Injected(fault, "write", path);
}

absl::Status FaultInjectingEnv::SyncPath(const std::string& path) {
  Fault fault;
  if (!Count(Op::kSync, path, &fault)) return base_->SyncPath(path);
  return Injected(fault == Fault::kShortWrite ? Fault::kIoError : fault, "fsync", path);
}

absl::Status FaultInjectingEnv::Rename(const std::string& from, const std::string& to) {
  Fault fault;
  if (!Count(Op::kRename, to, &fault)) return base_->Rename(from, to);
  return Injected(fault == Fault::kShortWrite ? Fault::kIoError : fault, "rename", to);
}

}  // namespace radarplace
