// 64-bit FNV-1a: the hash behind model ids, file checksums and shard keys. One
// definition, so that every stored id and checksum is computed the same way.
#pragma once

#include <cstddef>
#include <cstdint>

namespace radarplace {

inline constexpr uint64_t kFnv1aPrime = 0x100000001b3ull;
// FNV-1a's published offset basis (14695981039346656037).
inline constexpr uint64_t kFnv1aBasis = 0xcbf29ce484222325ull;
// The start of the checksums stored in files and of native weights' model ids
// (place images, route index checksums, sequence filter states, WeightsHash):
// 1469598103934665603, the published basis less its last digit. Any start hashes as
// well; this one stays so that every model id and file written so far stays valid.
inline constexpr uint64_t kStoredChecksumBasis = 1469598103934665603ull;

// FNV-1a over `size` bytes at `data`, continuing from `h` (so a hash can be built from
// several pieces: Fnv1a(b, nb, Fnv1a(a, na)) == Fnv1a of a then b).
inline uint64_t Fnv1a(const void* data, size_t size, uint64_t h = kFnv1aBasis) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (size_t i = 0; i < size; ++i) h = (h ^ p[i]) * kFnv1aPrime;
  return h;
}

}  // namespace radarplace
