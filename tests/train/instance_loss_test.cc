// The instance loss against hand-computed values and finite differences.
#include "lib/train/instance_loss.h"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

namespace radarplace::train {
namespace {

using Matrix = std::vector<std::vector<double>>;

std::vector<double> Unit(std::vector<double> v) {
  double n = 0;
  for (double x : v) n += x * x;
  n = std::sqrt(n);
  for (double& x : v) x /= n;
  return v;
}

// Straight transcription of the loss as lib/train/instance_loss.h states it, in doubles. Row i's term uses `anchor[i]`
// against `other[k]`; with anchor == other it is the loss itself, and varying only
// `anchor` gives the stop-gradient loss whose gradient the implementation returns.
double ReferenceLoss(const Matrix& anchor, const Matrix& other, double tau) {
  const int n = static_cast<int>(anchor.size());
  const int m = n / 2;
  double total = 0;
  for (int i = 0; i < n; ++i) {
    const auto a = Unit(anchor[i]);
    std::vector<double> e(n, 0.0);
    double denominator = 0;
    for (int k = 0; k < n; ++k) {
      if (k == i) continue;
      const auto b = Unit(other[k]);
      double s = 0;
      for (size_t d = 0; d < a.size(); ++d) s += a[d] * b[d];
      e[k] = std::exp(s / tau);
      denominator += e[k];
    }
    const int pair = (i + m) % n;
    double term = std::log(e[pair] / denominator);
    for (int k = 0; k < n; ++k) {
      if (k != i && k != pair) term += std::log(1.0 - e[k] / denominator);
    }
    total += term;
  }
  return -total / n;
}

torch::Tensor ToTensor(const Matrix& m) {
  auto t = torch::empty({static_cast<int64_t>(m.size()), static_cast<int64_t>(m[0].size())},
                        torch::kDouble);
  for (size_t i = 0; i < m.size(); ++i) {
    for (size_t d = 0; d < m[0].size(); ++d) t[i][d] = m[i][d];
  }
  return t;
}

TEST(InstanceLossTest, TwoInstancesByHand) {
  // x1 = x̂1 = (1, 0), x2 = x̂2 = (0, 1), τ = 1. Each row sees e^1 (its pair) and e^0
  // twice: p_pos = e/(2+e), p_neg = 1/(2+e), so
  // L = −[1 − log(2+e) + 2·log((1+e)/(2+e))] for every row.
  const double e = std::exp(1.0);
  const double expected = -(1.0 - std::log(2 + e) + 2 * std::log((1 + e) / (2 + e)));
  EXPECT_NEAR(expected, 1.02781, 1e-5);
  const Matrix x = {{1, 0}, {0, 1}, {1, 0}, {0, 1}};
  EXPECT_NEAR(InstanceLoss(ToTensor(x), 1.0).item<double>(), expected, 1e-9);
}

TEST(InstanceLossTest, ThreeInstancesMatchReferenceAtTauPointOne) {
  const Matrix x = {{0.3, -1.2, 0.5}, {1.0, 0.2, -0.1}, {-0.4, 0.1, 0.9},
                    {0.2, -1.0, 0.7}, {0.9, 0.4, 0.0},  {-0.6, 0.3, 1.1}};
  const double reference = ReferenceLoss(x, x, 0.1);
  EXPECT_NEAR(InstanceLoss(ToTensor(x), 0.1).item<double>(), reference, 1e-9);
  // Float32 (what training uses) agrees closely too.
  EXPECT_NEAR(InstanceLoss(ToTensor(x).to(torch::kFloat), 0.1).item<double>(), reference, 1e-4);
  // Well-separated pairs give a lower loss than a shuffled pairing.
  const Matrix shuffled = {x[0], x[1], x[2], x[4], x[5], x[3]};
  EXPECT_LT(reference, ReferenceLoss(shuffled, shuffled, 0.1));
}

TEST(InstanceLossTest, GradientFlowsThroughAnchorsOnlyAndMatchesFiniteDifferences) {
  const Matrix x = {{0.3, -1.2, 0.5}, {1.0, 0.2, -0.1}, {-0.4, 0.1, 0.9},
                    {0.2, -1.0, 0.7}, {0.9, 0.4, 0.0},  {-0.6, 0.3, 1.1}};
  auto t = ToTensor(x).requires_grad_(true);
  InstanceLoss(t, 0.1).backward();
  const auto grad = t.grad();
  const double h = 1e-6;
  for (size_t i = 0; i < x.size(); ++i) {
    for (size_t d = 0; d < x[0].size(); ++d) {
      Matrix plus = x, minus = x;
      plus[i][d] += h;
      minus[i][d] -= h;
      // Perturb the anchor copy only: the others are stop-gradient constants.
      const double numeric = (ReferenceLoss(plus, x, 0.1) - ReferenceLoss(minus, x, 0.1)) / (2 * h);
      EXPECT_NEAR(grad[i][d].item<double>(), numeric, 1e-5) << "row " << i << " dim " << d;
    }
  }
}

TEST(InstanceLossTest, CollapsedBatchIsFiniteAndRejectsOddRows) {
  auto same = torch::ones({4, 3});
  const double loss = InstanceLoss(same, 0.1).item<double>();
  EXPECT_TRUE(std::isfinite(loss));
  EXPECT_GT(loss, 1.0);
  EXPECT_THROW(InstanceLoss(torch::ones({3, 3}), 0.1), c10::Error);
  EXPECT_THROW(InstanceLoss(torch::ones({2, 3}), 0.1), c10::Error);
}

}  // namespace
}  // namespace radarplace::train
