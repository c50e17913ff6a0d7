// The weight average on a small network, against values worked out by hand.
#include "lib/train/weight_average.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include "tests/common/scratch_dir.h"

namespace radarplace::train {
namespace {

model::EmbeddingNet SmallNet() {
  model::NetworkConfig c;
  c.backbone = "lite";
  c.width = 32;
  c.dim = 8;
  return model::EmbeddingNet(c);
}

void FillParameters(model::EmbeddingNetImpl& net, float value) {
  torch::NoGradGuard no_grad;
  for (torch::Tensor& p : net.parameters()) p.fill_(value);
}

// Every parameter of `net` equals `value` (within float rounding).
bool AllParametersAre(model::EmbeddingNetImpl& net, double value) {
  for (const torch::Tensor& p : net.parameters()) {
    if (!torch::allclose(p, torch::full_like(p, value), /*rtol=*/1e-6, /*atol=*/1e-6)) return false;
  }
  return true;
}

TEST(WeightAverageTest, WarmsUpThenAveragesWithItsDecay) {
  model::EmbeddingNet net = SmallNet();
  FillParameters(*net, 0);
  WeightAverage average(*net, 0.2);
  // Update 1: d = min(0.2, 2/11) = 2/11; the average moves from 0 to 9/11 of 1.
  EXPECT_DOUBLE_EQ(average.DecayOfNextUpdate(), 2.0 / 11);
  FillParameters(*net, 1);
  average.Update(*net);
  // Update 2: d = min(0.2, 3/12) = 0.2; 0.2 · 9/11 + 0.8 · 3.
  EXPECT_DOUBLE_EQ(average.DecayOfNextUpdate(), 0.2);
  FillParameters(*net, 3);
  average.Update(*net);
  EXPECT_EQ(average.updates(), 2);
  const double expected = 0.2 * (9.0 / 11) + 0.8 * 3;

  average.Swap(*net);  // the network holds the average, the average the last weights
  EXPECT_TRUE(AllParametersAre(*net, expected));
  average.Swap(*net);
  EXPECT_TRUE(AllParametersAre(*net, 3));
}

TEST(WeightAverageTest, SavesAndLoadsTheAverageAndItsCount) {
  model::EmbeddingNet net = SmallNet();
  FillParameters(*net, 2);
  WeightAverage average(*net, 0.9);
  FillParameters(*net, 4);
  average.Update(*net);
  const std::string path = testing_util::ScratchPath("weight_average.pt");
  ASSERT_TRUE(average.Save(path).ok());

  WeightAverage loaded(*net, 0.9);  // starts at 4 with no updates
  ASSERT_TRUE(loaded.Load(path).ok());
  EXPECT_EQ(loaded.updates(), 1);
  EXPECT_DOUBLE_EQ(loaded.DecayOfNextUpdate(), average.DecayOfNextUpdate());
  loaded.Swap(*net);
  EXPECT_TRUE(AllParametersAre(*net, (2.0 / 11) * 2 + (9.0 / 11) * 4));

  // Another network's average is refused by shape, and leaves this one as it was.
  model::NetworkConfig wider;
  wider.backbone = "lite";
  wider.width = 32;
  wider.dim = 16;
  model::EmbeddingNet other(wider);
  WeightAverage mismatched(*other, 0.9);
  const absl::Status status = mismatched.Load(path);
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(std::string(status.message()).find("has shape"), std::string::npos) << status;
  EXPECT_EQ(mismatched.updates(), 0);
}

}  // namespace
}  // namespace radarplace::train
