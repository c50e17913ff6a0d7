#include "lib/place/distances.h"

#include <cmath>
#include <numeric>
#include <random>
#include <vector>

#include "gtest/gtest.h"

namespace radarplace::place {
namespace {

TEST(Distances, CosineAndEuclideanKnownValues) {
  const float a[] = {1, 0, 0};
  const float b[] = {0, 2, 0};
  const float c[] = {3, 0, 0};
  EXPECT_NEAR(CosineDistance(a, b, 3), 1.0f, 1e-6);
  EXPECT_NEAR(CosineDistance(a, c, 3), 0.0f, 1e-6);
  const float neg[] = {-1, 0, 0};
  EXPECT_NEAR(CosineDistance(a, neg, 3), 2.0f, 1e-6);
  EXPECT_NEAR(EuclideanDistance(a, b, 3), std::sqrt(5.0f), 1e-6);
}

TEST(Distances, KlKnownValuesAndDirection) {
  // 1-d: q = N(0, 1), p = N(1, 2): KL(q‖p) = ½[log 2 + (1 + 1)/2 − 1] = ½ log 2.
  const float mq[] = {0}, vq[] = {1}, mp[] = {1}, vp[] = {2};
  EXPECT_NEAR(KlDivergence(mq, vq, mp, vp, 1), 0.5 * std::log(2.0), 1e-6);
  // KL(p‖q) = ½[log ½ + (2 + 1)/1 − 1] = ½(2 − log 2): different, so the direction matters.
  EXPECT_NEAR(KlDivergence(mp, vp, mq, vq, 1), 0.5 * (2 - std::log(2.0)), 1e-6);
  EXPECT_NEAR(SymmetricKlDivergence(mq, vq, mp, vp, 1), 0.5, 1e-6);
  // Identical families: zero.
  EXPECT_NEAR(KlDivergence(mp, vp, mp, vp, 1), 0.0, 1e-7);
}

TEST(Distances, VarianceFloorKeepsZeroVarianceFinite) {
  const float m1[] = {0.5f, 0.5f}, m2[] = {0.5f, 0.4f}, zero[] = {0, 0};
  const float kl = KlDivergence(m1, zero, m2, zero, 2, 1e-4f);
  // Only dim 1 differs: ½ · (0.1² / 1e-4) = 50.
  EXPECT_NEAR(kl, 50.0f, 1e-2);
  EXPECT_TRUE(std::isfinite(KlDivergence(m1, zero, m2, zero, 2, 1e-6f)));
}

TEST(Distances, ShrinkageMovesVariancesTowardTheFamilysMean) {
  // Two families of T = 4 samples (3 degrees of freedom), one pseudo-sample.
  std::vector<float> v = {0.0f, 0.3f, 0.2f, 0.2f};
  ASSERT_TRUE(ShrinkFamilyVariances(v.data(), 2, 2, 4, 1.0).ok());
  EXPECT_NEAR(v[0], (3 * 0.0 + 0.15) / 4, 1e-7);  // a dead dimension gets the family's scale
  EXPECT_NEAR(v[1], (3 * 0.3 + 0.15) / 4, 1e-7);
  EXPECT_NEAR(v[2], 0.2, 1e-7);  // already at its mean: unchanged
  EXPECT_NEAR(v[3], 0.2, 1e-7);
  std::vector<float> raw = {0.0f, 0.3f};
  ASSERT_TRUE(ShrinkFamilyVariances(raw.data(), 1, 2, 4, 0.0).ok());
  EXPECT_EQ(raw, (std::vector<float>{0.0f, 0.3f}));
  EXPECT_FALSE(ShrinkFamilyVariances(raw.data(), 1, 2, 1, 1.0).ok());  // no variance from T = 1
  EXPECT_FALSE(ShrinkFamilyVariances(raw.data(), 1, 2, 4, -1.0).ok());
  EXPECT_FALSE(ShrinkFamilyVariances(raw.data(), 1, 2, 4, std::nan("")).ok());
}

TEST(Distances, VarianceScaleNormalizationKeepsShapeAndSetsTheGeometricMean) {
  // Two families: one twice as wide overall as the other in every dimension, with the
  // same shape (1 : 4 : 16). The floor 1e-3 lifts the second family's 0 before scaling.
  std::vector<float> v = {0.01f, 0.04f, 0.16f,  0.02f, 0.08f, 0.32f,  0.0f, 0.004f, 0.016f};
  const float floor = 1e-3f;
  // Row geometric means: 0.04, 0.08 and (1e-3 · 4e-3 · 1.6e-2)^(1/3) = 4e-3.
  EXPECT_NEAR(GeometricMeanVariance(v.data(), 3, 3, floor), std::cbrt(0.04 * 0.08 * 0.004), 1e-6);
  ASSERT_TRUE(NormalizeFamilyVarianceScale(v.data(), 3, 3, floor, 0.05).ok());
  for (int r = 0; r < 3; ++r) {
    EXPECT_NEAR(std::cbrt(double(v[r * 3]) * v[r * 3 + 1] * v[r * 3 + 2]), 0.05, 1e-6) << r;
    EXPECT_NEAR(v[r * 3 + 1] / v[r * 3], 4.0, 1e-4) << r;  // shape kept
    EXPECT_NEAR(v[r * 3 + 2] / v[r * 3 + 1], 4.0, 1e-4) << r;
  }
  // The first two rows differed only in scale: now they are the same family.
  EXPECT_NEAR(v[0], v[3], 1e-7);
  EXPECT_NEAR(v[2], v[5], 1e-7);
  EXPECT_TRUE(NormalizeFamilyVarianceScale(v.data(), 0, 3, floor, 0.05).ok());
  EXPECT_FALSE(NormalizeFamilyVarianceScale(v.data(), 3, 3, floor, 0.0).ok());
  EXPECT_FALSE(NormalizeFamilyVarianceScale(v.data(), 3, 3, floor, std::nan("")).ok());
  EXPECT_FALSE(NormalizeFamilyVarianceScale(v.data(), 3, 3, 0.0f, 0.05).ok());
  EXPECT_EQ(GeometricMeanVariance(v.data(), 0, 3, floor), 0.0);
}

TEST(Distances, AfterNormalizationKlNoLongerFavoursTheWiderPlace) {
  // A query equidistant from two places whose families have one shape but different
  // overall widths: raw KL prefers the wider place; with the scale removed they tie.
  const std::vector<float> q = {0.0f, 0.0f}, qv = {0.01f, 0.01f};
  const std::vector<float> p = {0.3f, 0.0f};
  std::vector<float> narrow = {0.01f, 0.02f}, wide = {0.04f, 0.08f};
  EXPECT_LT(KlDivergence(q.data(), qv.data(), p.data(), wide.data(), 2),
            KlDivergence(q.data(), qv.data(), p.data(), narrow.data(), 2));
  ASSERT_TRUE(NormalizeFamilyVarianceScale(narrow.data(), 1, 2, 1e-6f, 0.02).ok());
  ASSERT_TRUE(NormalizeFamilyVarianceScale(wide.data(), 1, 2, 1e-6f, 0.02).ok());
  EXPECT_NEAR(KlDivergence(q.data(), qv.data(), p.data(), wide.data(), 2),
              KlDivergence(q.data(), qv.data(), p.data(), narrow.data(), 2), 1e-3);
}

TEST(Distances, ParseMetric) {
  EXPECT_EQ(*ParseMetric("kl"), Metric::kKl);
  EXPECT_EQ(*ParseMetric("l2"), Metric::kEuclidean);
  EXPECT_EQ(*ParseMetric("euclidean"), Metric::kEuclidean);
  EXPECT_EQ(*ParseMetric("symmetric_kl"), Metric::kSymmetricKl);
  EXPECT_EQ(*ParseMetric("expected_cosine"), Metric::kExpectedCosine);
  EXPECT_STREQ(MetricName(Metric::kExpectedCosine), "expected_cosine");
  EXPECT_TRUE(MetricUsesVariance(Metric::kExpectedCosine));
  EXPECT_FALSE(MetricIsKl(Metric::kExpectedCosine));
  EXPECT_FALSE(ParseMetric("manhattan").ok());
}

TEST(Distances, ExpectedCosineIsTheMeanCosineDistanceBetweenUnitSamples) {
  // Two families of unit-length samples: the distance of their moments (population
  // variances) is exactly the mean of 1 − x·y over every pair of samples.
  std::mt19937 rng(7);
  std::normal_distribution<float> g(0, 1);
  const int d = 6, t = 40;
  auto family = [&](std::vector<float> centre, float spread) {
    std::vector<std::vector<float>> samples(t, std::vector<float>(d));
    for (auto& x : samples) {
      double nn = 0;
      for (int k = 0; k < d; ++k) nn += std::pow(x[k] = centre[k] + spread * g(rng), 2);
      for (int k = 0; k < d; ++k) x[k] /= std::sqrt(nn);
    }
    return samples;
  };
  const auto a = family({1, 0, 0, 0, 0, 0}, 0.3f), b = family({0.6f, 0.8f, 0, 0, 0, 0}, 0.5f);
  auto moments = [&](const std::vector<std::vector<float>>& xs, std::vector<float>* mean,
                     std::vector<float>* var) {
    mean->assign(d, 0);
    var->assign(d, 0);
    for (const auto& x : xs) {
      for (int k = 0; k < d; ++k) (*mean)[k] += x[k] / t;
    }
    for (const auto& x : xs) {
      for (int k = 0; k < d; ++k) (*var)[k] += std::pow(x[k] - (*mean)[k], 2) / t;
    }
  };
  std::vector<float> ma, va, mb, vb;
  moments(a, &ma, &va);
  moments(b, &mb, &vb);
  double pairs = 0;
  for (const auto& x : a) {
    for (const auto& y : b) pairs += 1.0 - std::inner_product(x.begin(), x.end(), y.begin(), 0.0);
  }
  pairs /= double(t) * t;
  EXPECT_NEAR(ExpectedCosineDistance(ma.data(), va.data(), mb.data(), vb.data(), d), pairs, 1e-5);
  // With no spread it is the cosine distance of unit vectors.
  const std::vector<float> zero(d, 0.0f), u = {1, 0, 0, 0, 0, 0}, w = {0.6f, 0.8f, 0, 0, 0, 0};
  EXPECT_NEAR(ExpectedCosineDistance(u.data(), zero.data(), w.data(), zero.data(), d),
              CosineDistance(u.data(), w.data(), d), 1e-6);
}

TEST(Distances, ExpectedCosineCountsTheWiderPlaceFarther) {
  // The case where KL prefers the wider of two equidistant places (above): the expected
  // cosine distance prefers the narrower one, by half the difference of their spreads.
  const std::vector<float> q = {0.0f, 0.0f}, qv = {0.01f, 0.01f};
  const std::vector<float> p = {0.3f, 0.0f};
  const std::vector<float> narrow = {0.01f, 0.02f}, wide = {0.04f, 0.08f};
  const float to_wide = ExpectedCosineDistance(q.data(), qv.data(), p.data(), wide.data(), 2);
  const float to_narrow = ExpectedCosineDistance(q.data(), qv.data(), p.data(), narrow.data(), 2);
  EXPECT_NEAR(to_wide - to_narrow, 0.5 * (0.12 - 0.03), 1e-6);
  EXPECT_LT(KlDivergence(q.data(), qv.data(), p.data(), wide.data(), 2),
            KlDivergence(q.data(), qv.data(), p.data(), narrow.data(), 2));
}

struct Families {
  std::vector<float> mean, var;
};

Families RandomFamilies(int n, int d, uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> g(0, 1);
  std::uniform_real_distribution<float> u(1e-3f, 0.05f);
  Families f;
  f.mean.resize(size_t(n) * d);
  f.var.resize(size_t(n) * d);
  for (int i = 0; i < n; ++i) {
    double nn = 0;
    for (int k = 0; k < d; ++k) nn += std::pow(f.mean[i * d + k] = g(rng), 2);
    for (int k = 0; k < d; ++k) f.mean[i * d + k] /= std::sqrt(nn);  // unit, like embeddings
    for (int k = 0; k < d; ++k) f.var[i * d + k] = u(rng) * 1e-2f;
  }
  f.var[3] = 0;  // one zero variance exercises the floor in both paths
  return f;
}

class BlockedMatrix : public ::testing::TestWithParam<Metric> {};

TEST_P(BlockedMatrix, MatchesNaiveAcrossOddBlockSizes) {
  const int n = 37, m = 53, d = 24;
  Families q = RandomFamilies(n, d, 1), p = RandomFamilies(m, d, 2);
  EmbeddingView qv{q.mean.data(), q.var.data(), n, d}, pv{p.mean.data(), p.var.data(), m, d};
  std::vector<float> naive, blocked;
  ASSERT_TRUE(NaiveDistanceMatrix(GetParam(), qv, pv, &naive).ok());
  DistanceMatrixOptions opt;
  opt.block_rows = 7;
  opt.block_cols = 10;
  ASSERT_TRUE(DistanceMatrix(GetParam(), qv, pv, &blocked, opt).ok());
  ASSERT_EQ(naive.size(), blocked.size());
  for (size_t i = 0; i < naive.size(); ++i) {
    EXPECT_NEAR(blocked[i], naive[i], 1e-3 * (1 + std::abs(naive[i]))) << "entry " << i;
  }
}

INSTANTIATE_TEST_SUITE_P(AllMetrics, BlockedMatrix,
                         ::testing::ValuesIn(kAllMetrics));

TEST(Distances, MatrixRejectsBadInput) {
  std::vector<float> a(6, 1.0f), out;
  EmbeddingView q{a.data(), nullptr, 2, 3}, p{a.data(), nullptr, 3, 2};
  EXPECT_FALSE(DistanceMatrix(Metric::kCosine, q, p, &out).ok());  // dims differ
  p.dim = 3;
  p.rows = 2;
  EXPECT_FALSE(DistanceMatrix(Metric::kKl, q, p, &out).ok());  // no variances
  EXPECT_FALSE(DistanceMatrix(Metric::kExpectedCosine, q, p, &out).ok());
  EXPECT_TRUE(DistanceMatrix(Metric::kCosine, q, p, &out).ok());
  EXPECT_EQ(out.size(), 4u);
  EXPECT_FALSE(DistanceMatrix(Metric::kCosine, q, p, nullptr).ok());
}

}  // namespace
}  // namespace radarplace::place
