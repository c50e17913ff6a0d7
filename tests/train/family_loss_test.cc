// The loss on MC-dropout families: its KL matrix against the formula, a hand-computed
// case, and gradient reaching every family's variances.
#include "lib/train/family_loss.h"

#include <cmath>

#include <gtest/gtest.h>

namespace radarplace::train {
namespace {

TEST(FamilyLossTest, KlMatrixIsTheDiagonalGaussianDivergence) {
  torch::manual_seed(2);
  const auto mean = torch::randn({4, 3}, torch::kDouble);
  const auto variance = torch::rand({4, 3}, torch::kDouble) + 0.1;
  const auto kl = FamilyKlMatrix(mean, variance);
  for (int i = 0; i < 4; ++i) {
    for (int k = 0; k < 4; ++k) {
      double want = 0;
      for (int j = 0; j < 3; ++j) {
        const double vi = variance[i][j].item<double>(), vk = variance[k][j].item<double>();
        const double d = mean[i][j].item<double>() - mean[k][j].item<double>();
        want += 0.5 * (std::log(vk / vi) + vi / vk + d * d / vk - 1);
      }
      EXPECT_NEAR(kl[i][k].item<double>(), want, 1e-9) << i << ", " << k;
    }
  }
  // Variances below the floor count as the floor.
  const auto tiny = FamilyKlMatrix(mean, torch::zeros({4, 3}, torch::kDouble), 0.5);
  const auto floored = FamilyKlMatrix(mean, torch::full({4, 3}, 0.5, torch::kDouble));
  EXPECT_TRUE(torch::allclose(tiny, floored));
}

TEST(FamilyLossTest, TwoInstancesByHand) {
  // Unit variances: KL = ½ |μ_i − μ_k|². Instances at (0, 0) and (2, 0), each its own
  // positive: KL 0 to the positive, 2 to each other row. The off-diagonal median is 2,
  // so at τ = 1 the logits are 0 for the positive and −1 for the two negatives, which is
  // InstanceLoss's two-instance case: L = −[1 − log(2+e) + 2·log((1+e)/(2+e))].
  const auto mean = torch::tensor({0.0, 0.0, 2.0, 0.0, 0.0, 0.0, 2.0, 0.0}, torch::kDouble)
                        .view({4, 2});
  const auto variance = torch::ones({4, 2}, torch::kDouble);
  const double e = std::exp(1.0);
  const double expected = -(1.0 - std::log(2 + e) + 2 * std::log((1 + e) / (2 + e)));
  EXPECT_NEAR(FamilyInstanceLoss(mean, variance, 1.0).item<double>(), expected, 1e-9);
  // The median makes it independent of KL's units: every variance ×4 gives KL ÷4 on the
  // means' part, and the log and trace terms stay 0.
  EXPECT_NEAR(FamilyInstanceLoss(mean, 4 * variance, 1.0).item<double>(), expected, 1e-9);
  EXPECT_THROW(FamilyInstanceLoss(mean.slice(0, 0, 3), variance.slice(0, 0, 3), 1.0), c10::Error);
}

TEST(FamilyLossTest, GradientReachesEveryFamilysVariances) {
  torch::manual_seed(4);
  auto mean = torch::randn({6, 5}, torch::kDouble).requires_grad_(true);
  auto variance = (torch::rand({6, 5}, torch::kDouble) + 0.2).requires_grad_(true);
  FamilyInstanceLoss(mean, variance, 0.1).backward();
  // Neither side of a pair is a constant: each row's variances get gradient as the
  // query of its own row and as the map place of the others'.
  for (int i = 0; i < 6; ++i) {
    EXPECT_GT(variance.grad()[i].abs().sum().item<double>(), 0) << i;
    EXPECT_GT(mean.grad()[i].abs().sum().item<double>(), 0) << i;
  }
}

TEST(FamilyLossTest, VariancesOnlyLeavesTheMeansWithoutGradient) {
  torch::manual_seed(5);
  const auto mean0 = torch::randn({6, 5}, torch::kDouble);
  const auto variance0 = torch::rand({6, 5}, torch::kDouble) + 0.2;
  auto both_mean = mean0.clone().requires_grad_(true);
  auto both_variance = variance0.clone().requires_grad_(true);
  const auto both = FamilyInstanceLoss(both_mean, both_variance, 0.1);
  both.backward();
  auto only_mean = mean0.clone().requires_grad_(true);
  auto only_variance = variance0.clone().requires_grad_(true);
  const auto only =
      FamilyInstanceLoss(only_mean, only_variance, 0.1, FamilyLossTrains::kVariancesOnly);
  only.backward();
  // The same loss; the means get nothing from it, and the variances exactly what they
  // get when both are trained (the means are constants of the variances' gradient).
  EXPECT_DOUBLE_EQ(only.item<double>(), both.item<double>());
  EXPECT_FALSE(only_mean.grad().defined() && only_mean.grad().abs().sum().item<double>() > 0);
  EXPECT_GT(both_mean.grad().abs().sum().item<double>(), 0);
  EXPECT_TRUE(torch::allclose(only_variance.grad(), both_variance.grad(), 1e-12, 1e-14));
  EXPECT_GT(only_variance.grad().abs().sum().item<double>(), 0);
}

}  // namespace
}  // namespace radarplace::train
