#include "lib/common/system_memory.h"

#include <gtest/gtest.h>

namespace radarplace {
namespace {

constexpr size_t kGiB = size_t{1} << 30;

TEST(SystemMemoryTest, TheSmallestLimitWins) {
  EXPECT_EQ(UsableMemoryBytes(24 * kGiB, "", ""), 24 * kGiB);
  EXPECT_EQ(UsableMemoryBytes(24 * kGiB, "max\n", ""), 24 * kGiB);
  EXPECT_EQ(UsableMemoryBytes(24 * kGiB, "4294967296\n", ""), 4 * kGiB);
  EXPECT_EQ(UsableMemoryBytes(24 * kGiB, "", "2147483648\n"), 2 * kGiB);
  // cgroup v1 without a limit reports a number near 2^63.
  EXPECT_EQ(UsableMemoryBytes(24 * kGiB, "", "9223372036854771712\n"), 24 * kGiB);
  EXPECT_EQ(UsableMemoryBytes(0, "1073741824", ""), kGiB);  // physical size unknown
  EXPECT_EQ(UsableMemoryBytes(24 * kGiB, "garbage", "-"), 24 * kGiB);
}

TEST(SystemMemoryTest, ThisMachineHasSome) {
  const size_t bytes = UsableMemoryBytes();
  EXPECT_GT(bytes, size_t{64} << 20);
  EXPECT_LT(bytes, size_t{1} << 50);
}

}  // namespace
}  // namespace radarplace
