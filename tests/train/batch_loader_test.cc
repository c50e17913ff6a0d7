// The background batch loader: images are the polar scan rolled first, then remapped,
// in step order, independent of thread count and cache.
#include "lib/train/batch_loader.h"

#include <algorithm>
#include <filesystem>

#include <gtest/gtest.h>

#include "lib/radar/azimuth_roll.h"
#include "lib/radar/cartesian.h"
#include "tests/common/scratch_dir.h"
#include "tests/train/tiny_foray.h"

namespace radarplace::train {
namespace {

// A 40-scan tiny foray written to scratch folder `name`, opened.
radar::Foray TinyForay(const std::string& name) {
  const std::string dir = radarplace::testing_util::ScratchPath(name);
  testing_util::WriteTinyForay(dir, testing_util::EvenTimes(40));
  auto foray = radar::Foray::Open(dir);
  EXPECT_TRUE(foray.ok()) << foray.status();
  return *std::move(foray);
}

TEST(BatchLoaderTest, ImagesAreRolledPolarScansRemappedInStepOrder) {
  const radar::Foray foray = TinyForay("foray");
  std::vector<radar::Foray> forays = {foray};
  auto sampler = BatchSampler::Create(Strategy::kVTR2, {2, 6}, {foray.timestamps_us()}, 64, 4);
  ASSERT_TRUE(sampler.ok());
  const radar::CartesianGeometry geometry{32, 1.0};
  BatchLoader cached(forays, *sampler, geometry, 7, 3, 8, 3, 2, 64 << 20);
  BatchLoader uncached(forays, *sampler, geometry, 7, 3, 8, 1, 1, 0);
  for (int64_t step = 3; step < 8; ++step) {
    auto a = cached.Next();
    auto b = uncached.Next();
    ASSERT_TRUE(a.ok() && b.ok());
    EXPECT_EQ(a->step, step);
    EXPECT_EQ(a->count, 8);
    EXPECT_EQ(a->images, b->images);
    EXPECT_EQ(a->plan.anchors, sampler->Sample(StepSeed(7, step)).anchors);
  }
  EXPECT_EQ(cached.Next().status().code(), absl::StatusCode::kOutOfRange);

  // One image by hand: RollAzimuths on the full scan, then the SDK conversion.
  BatchLoader loader(forays, *sampler, geometry, 7, 0, 1, 1, 1, 0);
  auto batch = loader.Next();
  ASSERT_TRUE(batch.ok());
  const ImageSpec spec = batch->plan.positives[0];
  ASSERT_NE(spec.roll, 0);
  auto scan = foray.ReadScan(spec.scan);
  ASSERT_TRUE(scan.ok());
  const auto rolled = radar::RollAzimuths(*scan, spec.roll);
  const auto expected = radar::PolarToCartesian::ForScan(geometry, rolled).Convert(rolled);
  const float* got = batch->images.data() + static_cast<size_t>(batch->count / 2) * 32 * 32;
  double energy = 0;
  for (int p = 0; p < 32 * 32; ++p) {
    EXPECT_FLOAT_EQ(got[p], expected[p]) << "pixel " << p;
    energy += got[p];
  }
  EXPECT_GT(energy, 0.0);  // the image is not blank
}

TEST(BatchLoaderTest, ConditionAugmentationIsPerImageAndAFunctionOfTheStep) {
  const radar::Foray foray = TinyForay("augmented_foray");
  std::vector<radar::Foray> forays = {foray};
  auto sampler = BatchSampler::Create(Strategy::kVT, {2, 6}, {foray.timestamps_us()}, 64, 4);
  ASSERT_TRUE(sampler.ok());
  const radar::CartesianGeometry geometry{32, 1.0};
  ConditionAugmentOptions gain;
  gain.gain_db = 6;
  BatchLoader plain(forays, *sampler, geometry, 7, 0, 2, 1, 1, 0);
  BatchLoader augmented(forays, *sampler, geometry, 7, 0, 2, 2, 2, 0, gain);
  BatchLoader again(forays, *sampler, geometry, 7, 0, 2, 1, 1, 0, gain);
  for (int step = 0; step < 2; ++step) {
    auto p = plain.Next(), a = augmented.Next(), b = again.Next();
    ASSERT_TRUE(p.ok() && a.ok() && b.ok());
    EXPECT_EQ(a->images, b->images) << "thread count changed the augmentation";
    const size_t n = 32 * 32;
    std::vector<float> offsets;
    for (int i = 0; i < a->count; ++i) {
      // Pixel 0 is a corner outside the radar's reach: it moves by exactly the gain.
      offsets.push_back(a->images[i * n] - p->images[i * n]);
    }
    std::sort(offsets.begin(), offsets.end());
    EXPECT_GT(offsets.back() - offsets.front(), 1e-3) << "every image got the same gain";
  }
}

}  // namespace
}  // namespace radarplace::train
