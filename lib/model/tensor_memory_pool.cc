#include "lib/model/tensor_memory_pool.h"

#include <malloc.h>
#include <sys/mman.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <new>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include <c10/core/Allocator.h>
#include <c10/core/CPUAllocator.h>
#include <c10/core/impl/alloc_cpu.h>

namespace radarplace::model {
namespace {

constexpr size_t kMiB = size_t{1} << 20;
constexpr size_t kPageBytes = 4096;
// Every block starts with this header; the tensor's data follows, 64-byte aligned as
// libtorch's own CPU allocator guarantees. The data pointer is also the deleter's context:
// oneDNN allocates through raw_allocate/raw_deallocate, which require data == context.
constexpr size_t kHeaderBytes = kPooledBlockOverheadBytes;

struct BlockHeader {
  size_t block_bytes;  // 0: a small block from libtorch's aligned malloc, not pooled
};

BlockHeader* HeaderOf(void* data) {
  return reinterpret_cast<BlockHeader*>(static_cast<char*>(data) - kHeaderBytes);
}

size_t RoundUp(size_t n, size_t step) { return (n + step - 1) / step * step; }

class TensorMemoryPool final : public c10::Allocator {
 public:
  c10::DataPtr allocate(size_t n) const override {
    const c10::Device cpu(c10::DeviceType::CPU);
    if (n == 0) return c10::DataPtr(nullptr, nullptr, &TensorMemoryPool::Free, cpu);
    void* base = nullptr;
    size_t block_bytes = 0;
    if (n < kPooledTensorMinBytes) {
      base = c10::alloc_cpu(n + kHeaderBytes);  // throws c10::Error when out of memory
    } else {
      block_bytes = TensorMemoryPoolBlockSize(n);
      base = TakeCached(block_bytes);
      if (base == nullptr) base = Map(block_bytes);
    }
    static_cast<BlockHeader*>(base)->block_bytes = block_bytes;
    void* data = static_cast<char*>(base) + kHeaderBytes;
    return c10::DataPtr(data, data, &TensorMemoryPool::Free, cpu);
  }

  c10::DeleterFnPtr raw_deleter() const override { return &TensorMemoryPool::Free; }

  void set_max_cached_bytes(size_t bytes) {
    std::vector<std::pair<void*, size_t>> drop;
    {
      std::lock_guard<std::mutex> lock(mu_);
      max_cached_bytes_ = bytes;
      TrimLocked(&drop);
      // glibc keeps up to this much free memory at the top of its heap before giving it
      // back (its default, 128 KiB, gave back every freed activation at once).
      mallopt(M_TRIM_THRESHOLD, static_cast<int>(std::clamp<size_t>(
                                    bytes, size_t{128} << 10, size_t{1} << 30)));
    }
    Unmap(drop);
  }

  void ReleaseCached() {
    std::vector<std::pair<void*, size_t>> drop;
    {
      std::lock_guard<std::mutex> lock(mu_);
      const size_t cap = max_cached_bytes_;
      max_cached_bytes_ = 0;
      TrimLocked(&drop);
      max_cached_bytes_ = cap;
    }
    Unmap(drop);
  }

  size_t max_cached_bytes() const {
    std::lock_guard<std::mutex> lock(mu_);
    return max_cached_bytes_;
  }

  TensorMemoryPoolStats Stats() const {
    std::lock_guard<std::mutex> lock(mu_);
    TensorMemoryPoolStats s;
    s.installed = true;
    s.max_cached_bytes = max_cached_bytes_;
    s.cached_bytes = cached_bytes_;
    s.in_use_bytes = in_use_bytes_;
    s.reused = reused_;
    s.mapped = mapped_;
    s.released = released_;
    return s;
  }

  static TensorMemoryPool* instance;

 private:
  static void Free(void* data) {
    if (data == nullptr) return;
    void* base = HeaderOf(data);
    if (HeaderOf(data)->block_bytes == 0) {
      c10::free_cpu(base);
    } else {
      instance->Give(base);
    }
  }

  void* TakeCached(size_t block_bytes) const {
    std::lock_guard<std::mutex> lock(mu_);
    auto it = free_.find(block_bytes);
    if (it == free_.end() || it->second.empty()) {
      ++mapped_;
      in_use_bytes_ += block_bytes;
      return nullptr;
    }
    void* base = it->second.back();
    it->second.pop_back();
    cached_bytes_ -= block_bytes;
    in_use_bytes_ += block_bytes;
    ++reused_;
    return base;
  }

  static void* Map(size_t block_bytes) {
    void* base = mmap(nullptr, block_bytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS,
                      -1, 0);
    if (base == MAP_FAILED) {
      instance->ForgetInUse(block_bytes);
      throw c10::Error({__func__, __FILE__, static_cast<uint32_t>(__LINE__)},
                       "radarplace tensor memory pool: cannot map " +
                           std::to_string(block_bytes) + " bytes: " + std::strerror(errno));
    }
    // Huge pages turn 512 page faults into one when the buffer is first touched; a kernel
    // without transparent huge pages ignores the advice.
    madvise(base, block_bytes, MADV_HUGEPAGE);
    return base;
  }

  void ForgetInUse(size_t block_bytes) const {
    std::lock_guard<std::mutex> lock(mu_);
    in_use_bytes_ -= block_bytes;
  }

  void Give(void* base) {
    const size_t block_bytes = static_cast<BlockHeader*>(base)->block_bytes;
    {
      std::lock_guard<std::mutex> lock(mu_);
      in_use_bytes_ -= block_bytes;
      if (cached_bytes_ + block_bytes <= max_cached_bytes_) {
        free_[block_bytes].push_back(base);
        cached_bytes_ += block_bytes;
        return;
      }
      ++released_;
    }
    munmap(base, block_bytes);
  }

  // Drops cached blocks, largest classes first, until the cache fits its cap.
  void TrimLocked(std::vector<std::pair<void*, size_t>>* drop) {
    while (cached_bytes_ > max_cached_bytes_) {
      auto largest = free_.end();
      for (auto it = free_.begin(); it != free_.end(); ++it) {
        if (!it->second.empty() && (largest == free_.end() || it->first > largest->first)) {
          largest = it;
        }
      }
      if (largest == free_.end()) break;
      drop->emplace_back(largest->second.back(), largest->first);
      largest->second.pop_back();
      cached_bytes_ -= largest->first;
      ++released_;
    }
  }

  static void Unmap(const std::vector<std::pair<void*, size_t>>& blocks) {
    for (const auto& [base, bytes] : blocks) munmap(base, bytes);
  }

  mutable std::mutex mu_;
  mutable std::unordered_map<size_t, std::vector<void*>> free_;
  size_t max_cached_bytes_ = 0;
  mutable size_t cached_bytes_ = 0;
  mutable size_t in_use_bytes_ = 0;
  mutable uint64_t reused_ = 0;
  mutable uint64_t mapped_ = 0;
  uint64_t released_ = 0;
};

// Never destroyed: tensors may still be freed while static objects are torn down at exit.
TensorMemoryPool* TensorMemoryPool::instance = nullptr;
std::mutex install_mu;

}  // namespace

size_t TensorMemoryPoolBlockSize(size_t n) {
  // Steps of 1/16 of the enclosing power of two: a freed block serves every later request
  // of its class, and rounding up wastes at most 1/16.
  const size_t total = n + kPooledBlockOverheadBytes;
  size_t power = kPageBytes;
  while (power < total) power <<= 1;
  return RoundUp(total, std::max(kPageBytes, power / 16));
}

namespace {

void InstallLocked(size_t max_cached_bytes) {
  // Below 1 MiB glibc's heap serves tensors; from 1 MiB the pool does. A fixed threshold
  // also keeps glibc from mapping 128 KiB-1 MiB blocks afresh: setting the trim threshold
  // below turns off its own adaptive threshold, which would otherwise have grown.
  mallopt(M_MMAP_THRESHOLD, static_cast<int>(kPooledTensorMinBytes));
  TensorMemoryPool::instance = new TensorMemoryPool();
  TensorMemoryPool::instance->set_max_cached_bytes(max_cached_bytes);
  // Priority above libtorch's registration so that a later re-registration of the
  // default allocator cannot silently undo ours.
  c10::SetCPUAllocator(TensorMemoryPool::instance, /*priority=*/1);
}

}  // namespace

void InstallTensorMemoryPool(size_t max_cached_bytes) {
  std::lock_guard<std::mutex> lock(install_mu);
  if (TensorMemoryPool::instance == nullptr) {
    InstallLocked(max_cached_bytes);
  } else {
    TensorMemoryPool::instance->set_max_cached_bytes(max_cached_bytes);
  }
}

bool EnsureTensorMemoryPool(size_t default_mib) {
  // The environment, read once, overrides every caller's default.
  static const std::optional<size_t> env_mib = []() -> std::optional<size_t> {
    const char* env = std::getenv("RADARPLACE_TENSOR_POOL_MB");
    if (env == nullptr || *env == '\0') return std::nullopt;
    char* end = nullptr;
    errno = 0;
    const unsigned long long value = std::strtoull(env, &end, 10);
    if (errno != 0 || *end != '\0' || env[0] == '-') {
      std::fprintf(stderr,
                   "RADARPLACE_TENSOR_POOL_MB: expected a whole number of MiB (0 = off), "
                   "got '%s'; the tensor memory pool stays off\n",
                   env);
      return 0;
    }
    return static_cast<size_t>(value);
  }();
  const size_t mib = env_mib.value_or(default_mib);
  if (mib == 0) return false;
  std::lock_guard<std::mutex> lock(install_mu);
  const size_t bytes = mib * kMiB;
  if (TensorMemoryPool::instance == nullptr) {
    InstallLocked(bytes);
  } else if (!env_mib.has_value() && TensorMemoryPool::instance->max_cached_bytes() < bytes) {
    TensorMemoryPool::instance->set_max_cached_bytes(bytes);
  }
  return true;
}

void ReleaseCachedTensorMemory() {
  std::lock_guard<std::mutex> lock(install_mu);
  if (TensorMemoryPool::instance != nullptr) TensorMemoryPool::instance->ReleaseCached();
}

TensorMemoryPoolStats GetTensorMemoryPoolStats() {
  std::lock_guard<std::mutex> lock(install_mu);
  if (TensorMemoryPool::instance == nullptr) return {};
  return TensorMemoryPool::instance->Stats();
}

}  // namespace radarplace::model
