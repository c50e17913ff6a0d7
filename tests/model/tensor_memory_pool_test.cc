// The tensor memory pool (lib/model/tensor_memory_pool): size classes, reuse, the cap,
// glibc keeping mid-size buffers, libtorch's raw allocation path (oneDNN's), threads, and
// that reused (stale) memory never changes what a network computes. Every test installs the pool itself, so the suite
// passes whether CTest runs each test in its own process or all run in one.
#include "lib/model/tensor_memory_pool.h"

#include <malloc.h>

#include <cmath>
#include <cstring>
#include <random>
#include <thread>
#include <vector>

#include <c10/core/CPUAllocator.h>
#include <gtest/gtest.h>
#include <torch/torch.h>

#include "lib/model/network_config.h"
#include "lib/model/networks.h"

namespace radarplace::model {
namespace {

constexpr size_t kMiB = size_t{1} << 20;
constexpr size_t kBigCap = size_t{4096} * kMiB;

// A float tensor of exactly `bytes` bytes.
torch::Tensor TensorOfBytes(size_t bytes) {
  return torch::empty({static_cast<int64_t>(bytes / sizeof(float))});
}

TEST(TensorMemoryPoolTest, BlockSizesCoverTheRequestAndWasteAtMostOneSixteenth) {
  EXPECT_EQ(TensorMemoryPoolBlockSize(kMiB), kMiB + 128 * 1024);  // class step 2 MiB / 16
  EXPECT_EQ(TensorMemoryPoolBlockSize(32 * kMiB), 36 * kMiB);       // class step 64 MiB / 16
  EXPECT_EQ(TensorMemoryPoolBlockSize(36 * kMiB - 64), 36 * kMiB);  // header fits exactly
  EXPECT_EQ(TensorMemoryPoolBlockSize(36 * kMiB - 63), 40 * kMiB);
  EXPECT_EQ(TensorMemoryPoolBlockSize(64 * kMiB), 64 * kMiB + 8 * kMiB);
  std::mt19937_64 rng(7);
  for (int i = 0; i < 2000; ++i) {
    const size_t n = kPooledTensorMinBytes + rng() % (size_t{3} << 30);
    const size_t block = TensorMemoryPoolBlockSize(n);
    ASSERT_GE(block, n + 64) << n;
    ASSERT_LE(block, (n + 64) + (n + 64) / 8) << n;  // ≤ 1/16 of the enclosing power of two
    ASSERT_EQ(block % 4096, 0u) << n;
    ASSERT_EQ(TensorMemoryPoolBlockSize(block - 64), block) << "a class's largest request";
  }
}

TEST(TensorMemoryPoolTest, AFreedLargeBufferIsHandedOutAgain) {
  InstallTensorMemoryPool(kBigCap);
  const auto before = GetTensorMemoryPoolStats();
  ASSERT_TRUE(before.installed);
  void* first = nullptr;
  {
    auto t = TensorOfBytes(40 * kMiB);
    first = t.data_ptr();
    EXPECT_EQ(reinterpret_cast<uintptr_t>(first) % 64, 0u) << "libtorch expects 64-byte alignment";
    EXPECT_GE(GetTensorMemoryPoolStats().in_use_bytes, before.in_use_bytes + 40 * kMiB);
  }
  EXPECT_GE(GetTensorMemoryPoolStats().cached_bytes, 40 * kMiB);
  auto again = TensorOfBytes(40 * kMiB);
  EXPECT_EQ(again.data_ptr(), first);
  EXPECT_EQ(GetTensorMemoryPoolStats().reused, before.reused + 1);
}

TEST(TensorMemoryPoolTest, SmallerTensorsBypassThePool) {
  InstallTensorMemoryPool(kBigCap);
  const auto before = GetTensorMemoryPoolStats();
  {
    auto t = torch::ones({1000});
    EXPECT_EQ(t.sum().item<float>(), 1000.f);
    auto mid = TensorOfBytes(kPooledTensorMinBytes - 4096);
    EXPECT_EQ(GetTensorMemoryPoolStats().in_use_bytes, before.in_use_bytes);
  }
  const auto after = GetTensorMemoryPoolStats();
  EXPECT_EQ(after.mapped, before.mapped);
  EXPECT_EQ(after.reused, before.reused);
}

// Below the pool's threshold glibc serves tensors from its heap and keeps freed memory
// for the next one instead of mapping and unmapping it (which costs a page fault per page).
TEST(TensorMemoryPoolTest, GlibcKeepsFreedMidSizeBuffersInItsHeap) {
  InstallTensorMemoryPool(kBigCap);
  const size_t bytes = kPooledTensorMinBytes - 4096;
  const auto before = mallinfo2();
  void* p = std::malloc(bytes);
  ASSERT_NE(p, nullptr);
  std::memset(p, 1, bytes);
  const auto during = mallinfo2();
  EXPECT_LT(during.hblkhd - before.hblkhd, bytes) << "the block was mapped on its own";
  std::free(p);
  EXPECT_GE(mallinfo2().fordblks, bytes) << "glibc gave the freed block back at once";
}

TEST(TensorMemoryPoolTest, TheCapBoundsWhatIsKeptNotWhatIsInUse) {
  InstallTensorMemoryPool(0);
  ReleaseCachedTensorMemory();
  const auto before = GetTensorMemoryPoolStats();
  { auto t = TensorOfBytes(40 * kMiB); }
  EXPECT_EQ(GetTensorMemoryPoolStats().cached_bytes, 0u);
  EXPECT_EQ(GetTensorMemoryPoolStats().released, before.released + 1);

  InstallTensorMemoryPool(100 * kMiB);
  {
    std::vector<torch::Tensor> live;
    for (int i = 0; i < 6; ++i) live.push_back(TensorOfBytes(40 * kMiB));  // 240 MiB in use
    EXPECT_GE(GetTensorMemoryPoolStats().in_use_bytes, 240 * kMiB);
  }
  EXPECT_LE(GetTensorMemoryPoolStats().cached_bytes, 100 * kMiB);
  EXPECT_GT(GetTensorMemoryPoolStats().cached_bytes, 0u);
  InstallTensorMemoryPool(50 * kMiB);  // lowering the cap trims at once
  EXPECT_LE(GetTensorMemoryPoolStats().cached_bytes, 50 * kMiB);
  InstallTensorMemoryPool(8 * kMiB);
  EXPECT_LE(GetTensorMemoryPoolStats().cached_bytes, 8 * kMiB);
  ReleaseCachedTensorMemory();
  EXPECT_EQ(GetTensorMemoryPoolStats().cached_bytes, 0u);
  InstallTensorMemoryPool(kBigCap);
}

// oneDNN allocates its buffers through raw_allocate/raw_deallocate, which require the
// data pointer to be the deleter's context, for small and large sizes alike.
TEST(TensorMemoryPoolTest, RawAllocationRoundTripsForEverySize) {
  InstallTensorMemoryPool(kBigCap);
  c10::Allocator* allocator = c10::GetCPUAllocator();
  for (size_t bytes : {size_t{1}, size_t{4096}, kPooledTensorMinBytes - 1, kPooledTensorMinBytes,
                       size_t{40} * kMiB}) {
    void* p = allocator->raw_allocate(bytes);
    ASSERT_NE(p, nullptr) << bytes;
    EXPECT_EQ(reinterpret_cast<uintptr_t>(p) % 64, 0u) << bytes;
    std::memset(p, 0xab, bytes);
    allocator->raw_deallocate(p);
  }
  // A zero-byte tensor has no storage to free.
  auto empty = torch::empty({0});
  EXPECT_EQ(empty.numel(), 0);
}

TEST(TensorMemoryPoolTest, ConcurrentThreadsNeverShareALiveBuffer) {
  InstallTensorMemoryPool(1024 * kMiB);
  const size_t in_use_before = GetTensorMemoryPoolStats().in_use_bytes;
  std::vector<std::thread> threads;
  std::vector<int> failures(4, 0);
  for (int w = 0; w < 4; ++w) {
    threads.emplace_back([w, &failures] {
      std::mt19937 rng(w);
      std::vector<torch::Tensor> live;
      for (int i = 0; i < 100; ++i) {
        const int64_t floats = (kPooledTensorMinBytes + rng() % (8 * kMiB)) / sizeof(float);
        live.push_back(torch::full({floats}, static_cast<float>(w * 1000 + i)));
        if (live.size() > 3) {
          // The oldest buffer must still hold what this thread wrote into it.
          const auto& t = live.front();
          const float expected = t[0].item<float>();
          if (!t.eq(expected).all().item<bool>()) ++failures[w];
          live.erase(live.begin());
        }
      }
    });
  }
  for (auto& t : threads) t.join();
  for (int w = 0; w < 4; ++w) EXPECT_EQ(failures[w], 0) << "thread " << w;
  EXPECT_EQ(GetTensorMemoryPoolStats().in_use_bytes, in_use_before);
}

// Kernels write every element they return, so a reused block's stale contents (here:
// NaN) must not reach the loss. Training steps with fresh, zeroed pages (cap 0) and with
// poisoned reused blocks must agree bit for bit. (Mid-size buffers reused from glibc's
// heap are stale too, in both runs.)
std::vector<float> ThreeTrainingSteps() {
  torch::manual_seed(3);
  NetworkConfig config;  // lite, W=128: the first activations of 12 images are pooled (12 MiB)
  EmbeddingNet net(config);
  net->train();
  torch::optim::Adam optimizer(net->parameters(), torch::optim::AdamOptions(3e-4));
  const auto x = torch::rand({12, 1, config.width, config.width});
  const auto target = torch::nn::functional::normalize(torch::randn({12, config.dim}));
  std::vector<float> losses;
  for (int i = 0; i < 3; ++i) {
    auto loss = (net->forward(x, true) - target).pow(2).sum();
    optimizer.zero_grad();
    loss.backward();
    optimizer.step();
    losses.push_back(loss.item<float>());
  }
  return losses;
}

TEST(TensorMemoryPoolTest, ReusedStaleMemoryNeverChangesTrainingResults) {
  torch::set_num_threads(1);
  InstallTensorMemoryPool(0);
  ReleaseCachedTensorMemory();
  const auto fresh = ThreeTrainingSteps();

  InstallTensorMemoryPool(kBigCap);
  {
    std::vector<torch::Tensor> poison;
    for (size_t bytes = kPooledTensorMinBytes; bytes <= 16 * kMiB; bytes += kMiB / 4) {
      poison.push_back(torch::full({static_cast<int64_t>(bytes / sizeof(float))}, NAN));
    }
  }
  const auto reused_before = GetTensorMemoryPoolStats().reused;
  const auto pooled = ThreeTrainingSteps();
  EXPECT_GT(GetTensorMemoryPoolStats().reused, reused_before) << "the steps reused no block";
  ASSERT_EQ(fresh.size(), pooled.size());
  for (size_t i = 0; i < fresh.size(); ++i) {
    EXPECT_TRUE(std::isfinite(pooled[i])) << "step " << i;
    EXPECT_EQ(fresh[i], pooled[i]) << "step " << i;
  }
}

}  // namespace
}  // namespace radarplace::model
