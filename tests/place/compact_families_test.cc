// Compact families: the PCA projection's stated properties, the 8-bit variance code's
// error bound, and a compact route index that finds its places, persists, and refuses
// a projection fit for another model.
#include <cmath>
#include <random>

#include "gtest/gtest.h"
#include "lib/place/family_projection.h"
#include "lib/place/route_index.h"
#include "lib/place/variance_codec.h"
#include "tests/place/place_fixtures.h"

namespace radarplace::place {
namespace {

constexpr int kIn = 48;
constexpr int kLatent = 6;

// Means (norm ≤ 1) lying in a kLatent-dim affine subspace around a common centre, so a
// kLatent-component PCA keeps all of their spread.
std::vector<Place> SubspacePlaces(int n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> g(0, 1);
  std::vector<std::vector<float>> basis(kLatent, std::vector<float>(kIn));
  for (auto& b : basis) for (float& v : b) v = g(rng);
  std::vector<float> centre(kIn);
  for (float& v : centre) v = g(rng);
  std::uniform_real_distribution<float> u(0.5f, 1.5f);
  std::vector<Place> places;
  for (int i = 0; i < n; ++i) {
    Place p;
    p.mean = centre;
    for (int l = 0; l < kLatent; ++l) {
      const float c = g(rng);
      for (int k = 0; k < kIn; ++k) p.mean[k] += 0.3f * c * basis[l][k];
    }
    p.variance.resize(kIn);
    for (float& v : p.variance) v = 1e-3f * u(rng);
    p.timestamp_us = i;
    p.run = "teach";
    places.push_back(std::move(p));
  }
  // One common scale brings every norm within the family bound and keeps the means in
  // their affine subspace (normalising each would bend it).
  double max_norm = 0;
  for (const Place& p : places) {
    double nn = 0;
    for (float v : p.mean) nn += double(v) * v;
    max_norm = std::max(max_norm, std::sqrt(nn));
  }
  for (Place& p : places) for (float& v : p.mean) v = static_cast<float>(v / max_norm);
  return places;
}

std::vector<float> Means(const std::vector<Place>& places) {
  std::vector<float> m;
  for (const Place& p : places) m.insert(m.end(), p.mean.begin(), p.mean.end());
  return m;
}

FamilyProjection FitOn(const std::vector<Place>& places, int k, bool whiten = false) {
  const auto means = Means(places);
  auto p = FamilyProjection::Fit("model-a", kIn, means.data(), places.size(), {k, whiten});
  EXPECT_TRUE(p.ok()) << p.status();
  return *p;
}

TEST(VarianceCodec, KeepsTheStatedRelativeErrorBound) {
  const VarianceCodec codec(1e-6f);
  EXPECT_LT(codec.max_relative_error(), 0.03);
  double worst = 0;
  for (double lv = std::log(1e-6); lv <= std::log(2.0); lv += 0.001) {
    const float v = static_cast<float>(std::exp(lv));
    const float back = codec.Decode(codec.Encode(v));
    worst = std::max(worst, std::fabs(back / std::max(v, 1e-6f) - 1.0));
    EXPECT_NEAR(codec.Inverse(codec.Encode(v)) * back, 1.0f, 1e-5);
  }
  EXPECT_LE(worst, codec.max_relative_error() + 1e-6);
  EXPECT_GT(worst, codec.max_relative_error() / 2);  // the bound is tight, not vacuous
  EXPECT_EQ(codec.Decode(codec.Encode(0.0f)), codec.Decode(0));
  EXPECT_NEAR(codec.Decode(codec.Encode(1e-9f)), 1e-6f, 1e-9);
}

TEST(FamilyProjection, KeepsDistancesOfMeansInItsSubspace) {
  const auto places = SubspacePlaces(300, 1);
  const FamilyProjection p = FitOn(places, kLatent);
  EXPECT_GT(p.explained_variance(), 0.999);
  std::vector<float> a(kLatent), b(kLatent);
  for (int i = 0; i < 20; ++i) {
    const Place& x = places[i];
    const Place& y = places[i + 100];
    ASSERT_TRUE(p.Project("model-a", x.mean.data(), nullptr, a.data(), nullptr).ok());
    ASSERT_TRUE(p.Project("model-a", y.mean.data(), nullptr, b.data(), nullptr).ok());
    double full = 0, projected = 0;
    for (int k = 0; k < kIn; ++k) full += std::pow(x.mean[k] - y.mean[k], 2);
    for (int k = 0; k < kLatent; ++k) projected += std::pow(a[k] - b[k], 2);
    EXPECT_NEAR(std::sqrt(projected), std::sqrt(full), 1e-3 * std::sqrt(full) + 1e-5);
  }
}

TEST(FamilyProjection, ProjectedVarianceIsAWeightedMeanOfTheFamilys) {
  const auto places = SubspacePlaces(200, 2);
  const FamilyProjection p = FitOn(places, 4);
  std::vector<float> m(4), v(4);
  Place q = places[5];
  for (int k = 0; k < kIn; ++k) q.variance[k] = 0.01f * (1 + k % 7);
  ASSERT_TRUE(p.Project("model-a", q.mean.data(), q.variance.data(), m.data(), v.data()).ok());
  for (float x : v) {
    EXPECT_GE(x, 0.01f * 0.999f);
    EXPECT_LE(x, 0.07f * 1.001f);
  }
}

TEST(FamilyProjection, RefusesAnotherModelsFamilies) {
  const FamilyProjection p = FitOn(SubspacePlaces(100, 3), 4);
  std::vector<float> m(4);
  const std::vector<float> mean(kIn, 0.1f);
  auto s = p.Project("model-b", mean.data(), nullptr, m.data(), nullptr);
  EXPECT_EQ(s.code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_NE(s.message().find("model-a"), std::string::npos);

  RouteIndexOptions o;
  o.projection = std::make_shared<const FamilyProjection>(p);
  o.model_id = "model-b";
  auto index = RouteIndex::Create(kIn, o);
  ASSERT_FALSE(index.ok());
  EXPECT_EQ(index.status().code(), absl::StatusCode::kFailedPrecondition);
  o.model_id = "model-a";
  EXPECT_FALSE(RouteIndex::Create(kIn + 1, o).ok());  // fit for another embedding length
  EXPECT_TRUE(RouteIndex::Create(kIn, o).ok());
}

TEST(FamilyProjection, FitRejectsImpossibleSizes) {
  const auto means = Means(SubspacePlaces(10, 4));
  EXPECT_FALSE(FamilyProjection::Fit("m", kIn, means.data(), 10, {kIn + 1}).ok());
  EXPECT_FALSE(FamilyProjection::Fit("m", kIn, means.data(), 10, {11}).ok());
  EXPECT_FALSE(FamilyProjection::Fit("m", kIn, means.data(), 10, {0}).ok());
}

TEST(FamilyProjection, RoundTripsAndRejectsCorruption) {
  const FamilyProjection p = FitOn(SubspacePlaces(100, 5), 5, /*whiten=*/true);
  const std::string bytes = p.Serialize();
  auto back = FamilyProjection::Deserialize(bytes);
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(back->model_id(), "model-a");
  EXPECT_EQ(back->out_dim(), 5);
  EXPECT_TRUE(back->whiten());
  EXPECT_EQ(back->search_scale(), p.search_scale());
  for (size_t at : {size_t{3}, bytes.size() / 2, bytes.size() - 1}) {
    std::string bad = bytes;
    bad[at] ^= 1;
    EXPECT_EQ(FamilyProjection::Deserialize(bad).status().code(), absl::StatusCode::kDataLoss);
  }
  EXPECT_FALSE(FamilyProjection::Deserialize(bytes.substr(0, bytes.size() - 9)).ok());
}

class CompactIndex : public ::testing::TestWithParam<bool> {};

// A compact index of `places` through a kLatent-component projection fit on them.
absl::StatusOr<RouteIndex> CompactIndexOf(const std::vector<Place>& places, bool whiten) {
  RouteIndexOptions o;
  o.projection = std::make_shared<const FamilyProjection>(FitOn(places, kLatent, whiten));
  o.model_id = "model-a";
  auto index = RouteIndex::Create(kIn, o);
  if (!index.ok()) return index.status();
  if (auto s = index->AddBatch(places); !s.ok()) return s;
  return index;
}

TEST_P(CompactIndex, FindsRevisitsLikeTheExactIndex) {
  const auto places = SubspacePlaces(600, 6);
  auto compact = CompactIndexOf(places, GetParam());
  ASSERT_TRUE(compact.ok()) << compact.status();
  RouteIndex exact(kIn);
  ASSERT_TRUE(exact.AddBatch(places).ok());
  EXPECT_TRUE(compact->compact());
  EXPECT_EQ(compact->stored_dim(), kLatent);
  EXPECT_LT(compact->MemoryBytes() * 2, exact.MemoryBytes());

  std::mt19937 rng(7);
  int agree = 0, found = 0;
  for (int i = 0; i < 600; i += 6) {
    Place q = places[i];
    std::normal_distribution<float> g(0, 2e-4f);
    for (float& v : q.mean) v += g(rng);
    for (Rerank rank : {Rerank::kKl, Rerank::kCosine}) {
      auto c = compact->Search(q.mean.data(), q.variance.data(), {1, 20, rank});
      auto e = exact.Search(q.mean.data(), q.variance.data(), {1, 20, rank});
      ASSERT_TRUE(c.ok() && e.ok()) << c.status() << e.status();
      found += (*c)[0].place_id == i;
      agree += (*c)[0].place_id == (*e)[0].place_id;
    }
  }
  EXPECT_GE(found, 190);  // of 200
  EXPECT_GE(agree, 190);

  // A stored place as its own query: distance ≈ 0 under both rankings.
  std::vector<float> d;
  ASSERT_TRUE(compact->PlaceDistances(30, {30, 31}, Rerank::kKl, &d).ok());
  EXPECT_NEAR(d[0], 0.0f, 1e-3);
  EXPECT_GT(d[1], d[0]);
  ASSERT_TRUE(compact->PlaceDistances(30, {30}, Rerank::kCosine, &d).ok());
  EXPECT_NEAR(d[0], 0.0f, 1e-5);
}

TEST_P(CompactIndex, PersistsItsProjectionAndCodes) {
  const auto places = SubspacePlaces(300, 8);
  auto compact = CompactIndexOf(places, GetParam());
  ASSERT_TRUE(compact.ok()) << compact.status();
  // Reloaded without being told about the projection: the image carries it.
  auto back = RouteIndex::Deserialize(compact->Serialize());
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_TRUE(back->compact());
  EXPECT_EQ(back->options().model_id, "model-a");
  EXPECT_TRUE(back->Serialize() == compact->Serialize());  // bit-identical reload
  for (int i = 0; i < 300; i += 31) {
    auto a = compact->Search(places[i].mean.data(), places[i].variance.data(), {5, 20});
    auto b = back->Search(places[i].mean.data(), places[i].variance.data(), {5, 20});
    ASSERT_TRUE(a.ok() && b.ok());
    for (size_t j = 0; j < a->size(); ++j) {
      EXPECT_EQ((*a)[j].place_id, (*b)[j].place_id);
      EXPECT_EQ((*a)[j].kl, (*b)[j].kl);
    }
  }
  // Queries are validated in the model's space before projection.
  std::vector<float> huge(kIn, 3e38f), var(kIn, 1e-3f);
  EXPECT_EQ(back->Search(huge.data(), var.data()).status().code(),
            absl::StatusCode::kInvalidArgument);
}

INSTANTIATE_TEST_SUITE_P(Whitening, CompactIndex, ::testing::Bool());

}  // namespace
}  // namespace radarplace::place
