// The route store's durability claims under injected faults (lib/common/
// fault_injecting_env.h): every write, fsync and rename of a commit is failed in turn,
// as EIO, ENOSPC and a short write. Each time the store must answer an error (or, once
// CURRENT names the new version, OK), serve exactly one whole version, leave no
// temporary folder behind, accept the next upload, and reopen from disk to the version
// it was serving.
#include <gtest/gtest.h>

#include <filesystem>

#include "lib/common/fault_injecting_env.h"
#include "server/route_store.h"
#include "tests/server/test_support.h"

namespace fs = std::filesystem;

namespace radarplace::server {
namespace {

using Op = FaultInjectingEnv::Op;
using Fault = FaultInjectingEnv::Fault;


bool HasTemporaryFolders(const std::string& data_dir) {
  for (const auto& e : fs::recursive_directory_iterator(data_dir)) {
    const std::string name = e.path().filename().string();
    if (name.rfind(".tmp", 0) == 0 || name.find(".tmp") != std::string::npos) return true;
  }
  return false;
}

// A store in a fresh folder doing its I/O through `env`, holding run "a" (5 places).
std::unique_ptr<RouteStore> StoreWithOneRun(FaultInjectingEnv* env, std::string* dir) {
  *dir = testing::MakeTempDir("fault");
  RouteStoreOptions options;
  options.env = env;
  auto store = RouteStore::Open(*dir, options, nullptr);
  EXPECT_TRUE(store.ok()) << store.status();
  if (!store.ok()) return nullptr;
  EXPECT_TRUE((*store)->Commit(testing::RandomTeachRun("a", 5, 1, 8)).ok());
  return std::move(*store);
}

// How many operations of `op` one appending commit performs.
int OpsPerCommit(Op op) {
  FaultInjectingEnv env;
  std::string dir;
  auto store = StoreWithOneRun(&env, &dir);
  env.ResetCounts();
  EXPECT_TRUE(store->Commit(testing::RandomTeachRun("b", 5, 2, 8)).ok());
  return env.count(op);
}

TEST(RouteStoreFaultTest, EveryFailedWriteSyncOrRenameLeavesOneWholeVersion) {
  int cases = 0;
  for (Op op : {Op::kWrite, Op::kSync, Op::kRename}) {
    const int ops = OpsPerCommit(op);
    ASSERT_GE(ops, 1);
    for (Fault fault : {Fault::kIoError, Fault::kNoSpace, Fault::kShortWrite}) {
      if (fault == Fault::kShortWrite && op != Op::kWrite) continue;
      for (int nth = 1; nth <= ops; ++nth) {
        SCOPED_TRACE(::testing::Message() << "op " << int(op) << " fault " << int(fault)
                                          << " nth " << nth);
        ++cases;
        FaultInjectingEnv env;
        std::string dir;
        std::unique_ptr<RouteStore> store = StoreWithOneRun(&env, &dir);
        ASSERT_NE(store, nullptr);

        env.FailNth(op, nth, fault);
        auto result = store->Commit(testing::RandomTeachRun("b", 7, 2, 8));
        ASSERT_TRUE(env.fired()) << env.trace();
        const auto served = store->Get("r");
        ASSERT_NE(served, nullptr);
        if (result.ok()) {
          // Only past the commit point (CURRENT renamed): the new version stands.
          EXPECT_EQ(served->info.version(), 2u);
          EXPECT_EQ(served->index->size(), 12u);
        } else {
          EXPECT_EQ(served->info.version(), 1u) << result.status();
          EXPECT_EQ(served->index->size(), 5u);
          if (fault == Fault::kNoSpace) {
            EXPECT_EQ(result.status().code(), absl::StatusCode::kResourceExhausted)
                << result.status();
          }
        }
        EXPECT_FALSE(HasTemporaryFolders(dir)) << env.trace();

        // The next upload goes through, and a restart serves what was served.
        auto next = store->Commit(testing::RandomTeachRun("c", 3, 3, 8));
        ASSERT_TRUE(next.ok()) << next.status() << "\n" << env.trace();
        const uint64_t version = (*next)->info.version();
        const uint64_t places = (*next)->info.num_places();
        store.reset();
        auto reopened = RouteStore::Open(dir, {}, nullptr);
        ASSERT_TRUE(reopened.ok()) << reopened.status();
        ASSERT_NE((*reopened)->Get("r"), nullptr) << "route lost";
        EXPECT_EQ((*reopened)->Get("r")->info.version(), version);
        EXPECT_EQ((*reopened)->Get("r")->index->size(), places);
        EXPECT_TRUE((*reopened)->Unavailable().empty());
      }
    }
  }
  EXPECT_GE(cases, 10);
}

TEST(RouteStoreFaultTest, FailedFirstUploadLeavesNoRoute) {
  for (Op op : {Op::kWrite, Op::kSync, Op::kRename}) {
    const std::string dir = testing::MakeTempDir("first");
    FaultInjectingEnv env;
    RouteStoreOptions options;
    options.env = &env;
    auto store = RouteStore::Open(dir, options, nullptr);
    ASSERT_TRUE(store.ok());
    env.FailNth(op, 1, Fault::kNoSpace);
    auto result = (*store)->Commit(testing::RandomTeachRun("a", 5, 1, 8));
    ASSERT_FALSE(result.ok());
    EXPECT_EQ((*store)->Get("r"), nullptr);
    EXPECT_FALSE(HasTemporaryFolders(dir));
    store->reset();
    auto reopened = RouteStore::Open(dir, {}, nullptr);
    ASSERT_TRUE(reopened.ok());
    EXPECT_EQ((*reopened)->Get("r"), nullptr);
    EXPECT_TRUE((*reopened)->Unavailable().empty());
  }
}

}  // namespace
}  // namespace radarplace::server
