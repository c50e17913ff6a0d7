// The file-system seam: the POSIX Env's atomic write and error codes, and the
// fault-injecting Env failing exactly the operation it was armed for.
#include "lib/common/env.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "lib/common/fault_injecting_env.h"
#include "tests/common/scratch_dir.h"

namespace radarplace {
namespace {

using Op = FaultInjectingEnv::Op;
using Fault = FaultInjectingEnv::Fault;

TEST(Env, AtomicWriteReplacesWholeAndLeavesNoTemporary) {
  const std::string dir = testing_util::ScratchDir("env-atomic");
  const std::string path = dir + "/f";
  Env* env = Env::Default();
  bool renamed = false;
  ASSERT_TRUE(env->WriteFileAtomically(path, "first", &renamed).ok());
  EXPECT_TRUE(renamed);
  ASSERT_TRUE(env->WriteFileAtomically(path, "second").ok());
  std::string back;
  ASSERT_TRUE(env->ReadFile(path, &back).ok());
  EXPECT_EQ(back, "second");
  auto listed = env->ListDir(dir);
  ASSERT_TRUE(listed.ok());
  ASSERT_EQ(listed->size(), 1u);
  EXPECT_EQ((*listed)[0].name, "f");
  EXPECT_FALSE((*listed)[0].is_directory);
}

TEST(Env, ErrorsNameThePathAndKind) {
  Env* env = Env::Default();
  std::string bytes;
  const auto missing = env->ReadFile("/nonexistent/radarplace/x", &bytes);
  EXPECT_EQ(missing.code(), absl::StatusCode::kNotFound);
  EXPECT_NE(missing.message().find("/nonexistent/radarplace/x"), std::string::npos);
  EXPECT_TRUE(env->RemoveAll("/nonexistent/radarplace/x").ok());  // absent is fine
  EXPECT_FALSE(env->ListDir("/nonexistent/radarplace").ok());
}

TEST(FaultInjectingEnv, FailsTheArmedOperationOnly) {
  const std::string dir = testing_util::ScratchDir("env-fault");
  FaultInjectingEnv env;
  env.FailNth(Op::kRename, 2, Fault::kNoSpace);
  EXPECT_TRUE(env.WriteFileAtomically(dir + "/a", "1").ok());  // rename 1
  bool renamed = true;
  const absl::Status second = env.WriteFileAtomically(dir + "/b", "2", &renamed);  // rename 2
  EXPECT_EQ(second.code(), absl::StatusCode::kResourceExhausted);
  EXPECT_FALSE(renamed);
  EXPECT_TRUE(env.fired());
  EXPECT_FALSE(std::filesystem::exists(dir + "/b"));
  auto listed = env.ListDir(dir);  // a and c; b's temporary file was removed
  ASSERT_TRUE(listed.ok());
  EXPECT_EQ(listed->size(), 1u);
  EXPECT_TRUE(env.WriteFileAtomically(dir + "/c", "3").ok());  // disarmed after firing
  listed = env.ListDir(dir);
  ASSERT_TRUE(listed.ok());
  EXPECT_EQ(listed->size(), 2u);
  EXPECT_EQ(env.count(Op::kRename), 3);
  // Each atomic write: one write, the file's fsync and the folder's fsync.
  EXPECT_EQ(env.count(Op::kWrite), 3);
  EXPECT_EQ(env.count(Op::kSync), 5);  // the failed rename skipped its folder sync
}

TEST(FaultInjectingEnv, ShortWriteLeavesATruncatedFile) {
  const std::string dir = testing_util::ScratchDir("env-short");
  FaultInjectingEnv env;
  env.FailNth(Op::kWrite, 1, Fault::kShortWrite);
  EXPECT_FALSE(env.WriteFile(dir + "/x", "0123456789", true).ok());
  std::string back;
  ASSERT_TRUE(env.ReadFile(dir + "/x", &back).ok());
  EXPECT_EQ(back, "01234");
  env.FailNth(Op::kSync, 1);
  EXPECT_EQ(env.WriteFile(dir + "/y", "data", true).code(), absl::StatusCode::kInternal);
}

}  // namespace
}  // namespace radarplace
