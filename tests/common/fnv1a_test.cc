#include "lib/common/fnv1a.h"

#include <cstring>
#include <string>

#include <gtest/gtest.h>

namespace radarplace {
namespace {

uint64_t Of(const std::string& s, uint64_t basis = kFnv1aBasis) {
  return Fnv1a(s.data(), s.size(), basis);
}

// The reference values of FNV-1a 64 (the FNV authors' test suite).
TEST(Fnv1aTest, MatchesThePublishedValues) {
  EXPECT_EQ(Of(""), 0xcbf29ce484222325ull);
  EXPECT_EQ(Of("a"), 0xaf63dc4c8601ec8cull);
  EXPECT_EQ(Of("foobar"), 0x85944171f73967e8ull);
}

TEST(Fnv1aTest, ContinuesFromAnEarlierPiece) {
  EXPECT_EQ(Fnv1a("bar", 3, Of("foo")), Of("foobar"));
  EXPECT_NE(Of("ab"), Of("ba"));
}

// The stored-checksum start is a different basis: the same bytes hash differently, and
// its value is pinned, since changing it would invalidate every model id and file.
TEST(Fnv1aTest, StoredChecksumBasisIsPinned) {
  EXPECT_EQ(kStoredChecksumBasis, 1469598103934665603ull);
  EXPECT_EQ(Of("", kStoredChecksumBasis), kStoredChecksumBasis);
  uint64_t by_hand = 1469598103934665603ull;
  for (unsigned char c : std::string("a")) by_hand = (by_hand ^ c) * 1099511628211ull;
  EXPECT_EQ(Of("a", kStoredChecksumBasis), by_hand);
  EXPECT_NE(Of("a", kStoredChecksumBasis), Of("a"));
}

}  // namespace
}  // namespace radarplace
