#include "server/embed_batcher.h"

#include <gtest/gtest.h>

#include <future>
#include <thread>

#include "server/testing/fake_embedder.h"

namespace radarplace::server {
namespace {

using testing::FakeEmbedder;
using testing::FakeEmbedderOptions;

std::vector<float> Image(int w, float value) { return std::vector<float>(w * w, value); }

TEST(EmbedBatcherTest, GathersConcurrentRequestsUpToMaxBatch) {
  FakeEmbedderOptions fake;
  fake.call_latency_us = 20'000;
  auto embedder = std::make_shared<FakeEmbedder>(fake);
  BatchingOptions options;
  options.max_batch = 4;
  options.max_queue_delay_us = 50'000;
  EmbedBatcher batcher(embedder, options, nullptr);
  std::vector<std::future<absl::StatusOr<std::vector<model::EmbeddingFamily>>>> calls;
  for (int i = 0; i < 8; ++i) {
    calls.push_back(std::async(std::launch::async, [&, i] {
      return batcher.Embed(Image(64, 0.1f * i), 1, {}, absl::InfiniteFuture());
    }));
  }
  FakeEmbedder reference;
  for (int i = 0; i < 8; ++i) {
    auto result = calls[i].get();
    ASSERT_TRUE(result.ok()) << result.status();
    ASSERT_EQ(result->size(), 1u);
    // Each caller gets the family of its own image, not a neighbour's in the batch.
    auto expected = reference.Embed(Image(64, 0.1f * i).data(), 1, {});
    EXPECT_EQ((*result)[0].mean, (*expected)[0].mean) << i;
  }
  EXPECT_EQ(embedder->max_batch_seen(), 4);
  EXPECT_LE(embedder->calls(), 4);
}

TEST(EmbedBatcherTest, MaxBatchOneRunsEveryRequestAlone) {
  auto embedder = std::make_shared<FakeEmbedder>();
  BatchingOptions options;
  options.max_batch = 1;
  EmbedBatcher batcher(embedder, options, nullptr);
  std::vector<std::thread> threads;
  for (int i = 0; i < 6; ++i) {
    threads.emplace_back([&] { ASSERT_TRUE(batcher.Embed(Image(64, 0.5f), 1, {}, absl::InfiniteFuture()).ok()); });
  }
  for (auto& t : threads) t.join();
  EXPECT_EQ(embedder->calls(), 6);
  EXPECT_EQ(embedder->max_batch_seen(), 1);
}

TEST(EmbedBatcherTest, DifferentSampleCountsAreNotMixed) {
  FakeEmbedderOptions fake;
  fake.call_latency_us = 10'000;
  auto embedder = std::make_shared<FakeEmbedder>(fake);
  BatchingOptions options;
  options.max_batch = 8;
  options.max_queue_delay_us = 30'000;
  EmbedBatcher batcher(embedder, options, nullptr);
  model::EmbedOptions eight;
  eight.samples = 8;
  auto a = std::async(std::launch::async, [&] { return batcher.Embed(Image(64, 0.2f), 1, {}, absl::InfiniteFuture()); });
  auto b = std::async(std::launch::async, [&] { return batcher.Embed(Image(64, 0.3f), 1, eight, absl::InfiniteFuture()); });
  auto ra = a.get();
  auto rb = b.get();
  ASSERT_TRUE(ra.ok() && rb.ok());
  EXPECT_EQ((*ra)[0].samples, 24);
  EXPECT_EQ((*rb)[0].samples, 8);
}

TEST(EmbedBatcherTest, RejectsBadShapesAndPastDeadlines) {
  auto embedder = std::make_shared<FakeEmbedder>();
  EmbedBatcher batcher(embedder, {}, nullptr);
  EXPECT_EQ(batcher.Embed(std::vector<float>(10), 1, {}, absl::InfiniteFuture()).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(batcher.Embed(Image(64, 0.f), 1, {}, absl::Now() - absl::Seconds(1)).status().code(),
            absl::StatusCode::kDeadlineExceeded);
}

TEST(EmbedBatcherTest, DestructionFailsQueuedWork) {
  FakeEmbedderOptions fake;
  fake.call_latency_us = 200'000;
  auto embedder = std::make_shared<FakeEmbedder>(fake);
  BatchingOptions options;
  options.max_batch = 1;
  auto batcher = std::make_unique<EmbedBatcher>(embedder, options, nullptr);
  auto first = std::async(std::launch::async, [&] { return batcher->Embed(Image(64, 0.f), 1, {}, absl::InfiniteFuture()); });
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  auto second = std::async(std::launch::async, [&] { return batcher->Embed(Image(64, 0.f), 1, {}, absl::InfiniteFuture()); });
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  batcher.reset();
  EXPECT_TRUE(first.get().ok());  // already running: finishes
  EXPECT_EQ(second.get().status().code(), absl::StatusCode::kUnavailable);
}

}  // namespace
}  // namespace radarplace::server
