// A process-wide cache of large CPU tensor buffers, and glibc told to keep the rest.
//
// Why: a training step or an embedding batch allocates the same activation and gradient
// buffers every time (megabytes to hundreds of MiB). By default glibc hands blocks above
// its mmap threshold back to the kernel on free and trims its heap eagerly, so every step
// pays a page fault per 4 KiB page to get the memory again; on the 2-core machines this
// project runs on, that made a lite training step 2-3x slower. Installing the pool
//  - serves requests of 1 MiB and more from a cache of freed blocks by size class, backed
//    by transparent huge pages where allowed, on any thread (glibc's per-thread arenas are
//    64 MiB heaps that it maps and unmaps as batches come and go: on a server's worker
//    thread a 16-image lite batch took 71 ms with them, 20 ms with the pool), and
//  - fixes glibc's mmap threshold at the same 1 MiB and raises its trim threshold to the
//    cap (at most 1 GiB), so smaller buffers stay in the heap instead of being returned.
//
// Installed once per process by the trainer (cap 8 GiB) and by LoadEmbedder (1 GiB); the
// environment variable RADARPLACE_TENSOR_POOL_MB overrides the cap on cached (free, kept)
// bytes for every caller, and 0 turns the pool off. Memory in use is never limited by the
// cap: it bounds what is kept beyond the working set (the pool's blocks, and the free top
// of glibc's heap). Thread-safe. Torch-free.
#pragma once

#include <cstddef>
#include <cstdint>

namespace radarplace::model {

struct TensorMemoryPoolStats {
  bool installed = false;
  size_t max_cached_bytes = 0;
  size_t cached_bytes = 0;     // free blocks kept for reuse
  size_t in_use_bytes = 0;     // pooled blocks handed out and not yet freed
  uint64_t reused = 0;         // large requests served from the cache
  uint64_t mapped = 0;         // large requests that needed fresh memory
  uint64_t released = 0;       // freed blocks returned to the kernel (cache full)
};

// Requests of at least this many bytes are pooled; smaller ones go to libtorch's aligned
// malloc (glibc's heap: the pool sets glibc's mmap threshold to this value).
inline constexpr size_t kPooledTensorMinBytes = size_t{1} << 20;

// Default caps on kept free memory, in MiB: training allocates the largest buffers and runs
// alone on its machine; an embedding service shares a pod's memory limit.
inline constexpr size_t kTrainingTensorPoolMiB = 8192;
inline constexpr size_t kEmbeddingTensorPoolMiB = 1024;

// What a pooled block holds beyond the request: a 64-byte header.
inline constexpr size_t kPooledBlockOverheadBytes = 64;

// Installs the pool as libtorch's CPU allocator with the given cap, unless one is already
// installed (then only the cap changes). Tensors allocated before keep their own deleter,
// so installing at any time is safe.
void InstallTensorMemoryPool(size_t max_cached_bytes);

// Installs the pool unless it is there, with a cap of RADARPLACE_TENSOR_POOL_MB when that is
// set, else `default_mib`; a later call with a larger default raises the cap (the
// environment, when set, always wins). Returns false when the pool is off: the variable is
// 0, or malformed (reported on stderr once; the pool stays off).
bool EnsureTensorMemoryPool(size_t default_mib);

// Returns every cached (free) block to the kernel now.
void ReleaseCachedTensorMemory();

TensorMemoryPoolStats GetTensorMemoryPoolStats();

// The size of the block the pool would use for an n-byte request (n ≥ kPooledTensorMinBytes),
// overhead included. Exposed for tests: classes step by 1/16 of the enclosing power of two
// (whole 4 KiB pages at least), so rounding wastes at most 1/16.
size_t TensorMemoryPoolBlockSize(size_t n);

}  // namespace radarplace::model
