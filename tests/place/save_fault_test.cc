// Writers outside the route store under injected file-system faults: a route image
// (RouteIndex::Save) and a model's projection (FamilyProjection::Save) replace their
// file atomically, so every failed write, fsync or rename of a save leaves the previous
// file whole and loadable, no temporary file beside it, and the next save succeeds.
// These writers take no Env of their own; ScopedDefaultEnv routes them through one.
#include <gtest/gtest.h>

#include <functional>
#include <random>
#include <string>

#include "lib/common/env.h"
#include "lib/common/fault_injecting_env.h"
#include "lib/place/family_projection.h"
#include "lib/place/route_index.h"
#include "tests/common/scratch_dir.h"
#include "tests/place/place_fixtures.h"

namespace radarplace::place {
namespace {

using Op = FaultInjectingEnv::Op;
using Fault = FaultInjectingEnv::Fault;

std::string Read(const std::string& path) {
  std::string bytes;
  EXPECT_TRUE(Env::Default()->ReadFile(path, &bytes).ok()) << path;
  return bytes;
}

// Runs `save` (which writes `new_bytes` to `path`, now holding `old_bytes`) once per
// operation it performs, failing that operation under each fault that applies. Returns
// the number of failed saves checked.
int CheckEveryFailurePoint(const std::string& dir, const std::string& path,
                           const std::string& old_bytes, const std::string& new_bytes,
                           const std::function<absl::Status()>& save,
                           const std::function<absl::Status(const std::string&)>& load) {
  FaultInjectingEnv faults;
  ScopedDefaultEnv scoped(&faults);
  // A clean save to count its operations, then the old file back.
  EXPECT_TRUE(save().ok());
  const int counts[3] = {faults.count(Op::kWrite), faults.count(Op::kSync), faults.count(Op::kRename)};
  EXPECT_GE(counts[0], 1);
  EXPECT_GE(counts[1], 1);
  EXPECT_GE(counts[2], 1);
  int checked = 0;
  for (Op op : {Op::kWrite, Op::kSync, Op::kRename}) {
    for (Fault fault : {Fault::kIoError, Fault::kNoSpace, Fault::kShortWrite}) {
      if (fault == Fault::kShortWrite && op != Op::kWrite) continue;
      for (int nth = 1; nth <= counts[static_cast<int>(op)]; ++nth) {
        EXPECT_TRUE(Env::Default()->WriteFileAtomically(path, old_bytes).ok());
        faults.ResetCounts();
        faults.FailNth(op, nth, fault);
        const absl::Status s = save();
        faults.Disarm();
        ++checked;
        SCOPED_TRACE(::testing::Message() << "op " << static_cast<int>(op) << " #" << nth
                                          << " fault " << static_cast<int>(fault) << "; "
                                          << faults.trace());
        EXPECT_TRUE(faults.fired());
        EXPECT_FALSE(s.ok());
        if (fault == Fault::kNoSpace) {
          EXPECT_EQ(s.code(), absl::StatusCode::kResourceExhausted) << s;
        }
        // Whole old file, or — when only the folder's fsync after the rename failed —
        // whole new file; never a mixture, never a truncated one.
        const std::string now = Read(path);
        const bool after_rename = op == Op::kSync && nth == counts[1];
        if (after_rename) {
          EXPECT_TRUE(now == old_bytes || now == new_bytes);
        } else {
          EXPECT_TRUE(now == old_bytes) << "the previous file changed";
        }
        EXPECT_TRUE(load(path).ok());
        auto listed = Env::Default()->ListDir(dir);
        EXPECT_TRUE(listed.ok() && listed->size() == 1u) << "a temporary file was left behind";
      }
    }
  }
  EXPECT_TRUE(save().ok());  // disarmed: the next save goes through
  EXPECT_EQ(Read(path), new_bytes);
  return checked;
}

std::vector<Place> Places(int n, int d, uint32_t seed) {
  std::mt19937 rng(seed);
  std::vector<Place> places;
  for (int i = 0; i < n; ++i) places.push_back(MakePlace(d, &rng, 1000 + i));
  return places;
}

TEST(SaveFaultTest, FailedRouteImageSaveKeepsThePreviousImage) {
  const std::string dir = testing_util::ScratchDir("save-fault-route");
  const std::string path = dir + "/index.bin";
  RouteIndexOptions options;
  options.search.kind = SearchKind::kHnsw;
  auto old_index = RouteIndex::Create(32, options);
  auto new_index = RouteIndex::Create(32, options);
  ASSERT_TRUE(old_index.ok() && new_index.ok());
  ASSERT_TRUE(old_index->AddBatch(Places(40, 32, 1)).ok());
  ASSERT_TRUE(new_index->AddBatch(Places(60, 32, 2)).ok());
  ASSERT_TRUE(old_index->Save(path).ok());
  const std::string old_bytes = Read(path), new_bytes = new_index->Serialize();
  ASSERT_NE(old_bytes, new_bytes);
  const int checked = CheckEveryFailurePoint(
      dir, path, old_bytes, new_bytes, [&] { return new_index->Save(path); },
      [](const std::string& p) { return RouteIndex::Load(p).status(); });
  EXPECT_GE(checked, 7);  // write ×3 faults, two fsyncs ×2, rename ×2
}

TEST(SaveFaultTest, FailedProjectionSaveKeepsThePreviousProjection) {
  const std::string dir = testing_util::ScratchDir("save-fault-projection");
  const std::string path = dir + "/projection.bin";
  std::vector<float> means;
  for (const Place& p : Places(50, 24, 3)) means.insert(means.end(), p.mean.begin(), p.mean.end());
  auto old_projection = FamilyProjection::Fit("model-a", 24, means.data(), 50, {8, false});
  auto new_projection = FamilyProjection::Fit("model-a", 24, means.data(), 50, {12, true});
  ASSERT_TRUE(old_projection.ok() && new_projection.ok());
  ASSERT_TRUE(old_projection->Save(path).ok());
  const std::string old_bytes = Read(path), new_bytes = new_projection->Serialize();
  ASSERT_NE(old_bytes, new_bytes);
  CheckEveryFailurePoint(
      dir, path, old_bytes, new_bytes, [&] { return new_projection->Save(path); },
      [](const std::string& p) { return FamilyProjection::Load(p).status(); });
  auto back = FamilyProjection::Load(path);
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(back->out_dim(), 12);
}

}  // namespace
}  // namespace radarplace::place
