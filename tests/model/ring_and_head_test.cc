// The heading-invariant ring trunk, the projection head and content-seeded families.
#include <fstream>
#include <iterator>

#include <gtest/gtest.h>

#include "lib/model/embedder.h"
#include "lib/model/model_folder.h"
#include "lib/model/model_manifest.h"
#include "lib/model/networks.h"
#include "tests/common/scratch_dir.h"

namespace radarplace::model {
namespace {

NetworkConfig Config(const std::string& backbone, const std::string& head, int width = 64,
                     int dim = 32) {
  NetworkConfig c;
  c.backbone = backbone;
  c.head = head;
  c.width = width;
  c.dim = dim;
  c.dropout = 0.2;
  return c;
}

// Sparse bright blobs on a dark background, like radar returns.
torch::Tensor BlobImages(int n, int w, int seed) {
  torch::manual_seed(seed);
  auto img = torch::zeros({n, 1, w, w});
  auto pos = torch::randint(4, w - 4, {n, 12, 2});
  for (int i = 0; i < n; ++i) {
    for (int b = 0; b < 12; ++b) {
      const int64_t r = pos[i][b][0].item<int64_t>(), c = pos[i][b][1].item<int64_t>();
      img.index_put_({i, 0, torch::indexing::Slice(r - 2, r + 2), torch::indexing::Slice(c - 2, c + 2)},
                     0.5 + 0.5 * (b % 3) / 2.0);
    }
  }
  return img;
}

double MaxCosineDistance(const torch::Tensor& a, const torch::Tensor& b) {
  return (1 - (a * b).sum(1)).max().item<double>();
}

TEST(RingTrunkTest, EmbeddingIsInvariantToHeadingWhereLiteIsNot) {
  torch::manual_seed(3);
  EmbeddingNet ring(Config("ring", "projection", 128));
  torch::manual_seed(3);
  EmbeddingNet lite(Config("lite", "projection", 128));
  ring->eval();
  lite->eval();
  torch::NoGradGuard no_grad;
  const auto images = BlobImages(4, 128, 7);
  // At W=128 a quarter turn of the Cartesian image shifts the polar grid by 32 azimuth
  // cells, a multiple of the trunk's azimuth stride; a half turn is the reversed road.
  for (int quarter : {1, 2, 3}) {
    const auto turned = torch::rot90(images, quarter, {2, 3}).contiguous();
    EXPECT_LT(MaxCosineDistance(ring->forward(images, false), ring->forward(turned, false)), 1e-4)
        << quarter;
    EXPECT_GT(MaxCosineDistance(lite->forward(images, false), lite->forward(turned, false)), 1e-3)
        << quarter;
  }
  // Not invariant to everything: different scenes stay apart.
  const auto others = BlobImages(4, 128, 8);
  EXPECT_GT(MaxCosineDistance(ring->forward(images, false), ring->forward(others, false)), 1e-3);
}

TEST(RingTrunkTest, FeatureSizeFollowsWidthAndBadWidthsAreRefused) {
  EXPECT_EQ(EmbeddingNetImpl(Config("ring", "projection", 64)).feature_dim(), 2 * 128 * 4);
  EXPECT_EQ(EmbeddingNetImpl(Config("ring", "projection", 128)).feature_dim(), 2 * 128 * 8);
  const auto bad = Config("ring", "projection", 80).Validate();
  EXPECT_FALSE(bad.ok());
  EXPECT_NE(bad.message().find("multiple of 32"), std::string::npos) << bad.message();
  const auto bad_head = Config("lite", "mlp").Validate();
  EXPECT_NE(bad_head.message().find("head"), std::string::npos) << bad_head.message();
  EXPECT_EQ(PresetConfig("ring")->backbone, "ring");
  EXPECT_EQ(PresetConfig("ring")->head, "projection");
  EXPECT_EQ(PresetConfig("paper")->head, "classifier");  // the paper's head, unchanged
}

// Per-dimension variance of a T=24 family of every image.
torch::Tensor FamilyVariance(EmbeddingNetImpl& net, const torch::Tensor& images) {
  torch::NoGradGuard no_grad;
  const auto hidden = net.HeadPre(net.Trunk(images)).repeat_interleave(24, 0);
  const auto samples = net.HeadPost(hidden, true, at::make_generator<at::CPUGeneratorImpl>(5));
  return samples.view({images.size(0), 24, -1}).var(1, /*unbiased=*/false);
}

TEST(HeadTest, ProjectionFamiliesVaryInEveryDimensionClassifierOnesDoNot) {
  torch::manual_seed(1);
  EmbeddingNet projection(Config("lite", "projection", 32, 64));
  torch::manual_seed(1);
  EmbeddingNet classifier(Config("lite", "classifier", 32, 64));
  const auto images = BlobImages(3, 32, 2);
  const auto pv = FamilyVariance(*projection, images);
  const auto cv = FamilyVariance(*classifier, images);
  EXPECT_EQ((pv == 0).sum().item<int64_t>(), 0);
  // ReLU → Dropout at the end: a dimension that is 0 in every sample has variance 0.
  EXPECT_GT((cv == 0).sum().item<int64_t>(), 0);
  // Both heads keep torchvision's parameter names.
  for (auto* net : {&projection, &classifier}) {
    const auto params = (*net)->named_parameters();
    EXPECT_TRUE(params.contains("classifier.0.weight"));
    EXPECT_TRUE(params.contains("classifier.3.weight"));
  }
}

TEST(EmbedderTest, ContentSeededFamilyIsAFunctionOfItsScan) {
  const std::string dir = testing_util::ScratchDir("content_seeded");
  EmbeddingNet net(Config("ring", "projection", 64, 16));
  ASSERT_TRUE(SaveModelFolder(dir, *net, {}).ok());
  auto embedder = LoadEmbedder(dir, {.threads = 1});
  ASSERT_TRUE(embedder.ok()) << embedder.status();
  EXPECT_EQ((*embedder)->info().head, "projection");
  const auto t = BlobImages(3, 64, 4).contiguous();
  const float* images = t.data_ptr<float>();
  const size_t pixels = 64 * 64;
  auto batch = (*embedder)->Embed(images, 3, {.samples = 12});
  auto alone = (*embedder)->Embed(images + pixels, 1, {.samples = 12});
  auto again = (*embedder)->Embed(images, 3, {.samples = 12});
  ASSERT_TRUE(batch.ok() && alone.ok() && again.ok());
  // Same scan, same masks: alone or in a batch. Only float rounding differs between batch
  // sizes (the BLAS kernels block differently); the same call repeats bit for bit.
  for (int k = 0; k < 16; ++k) {
    EXPECT_NEAR((*alone)[0].mean[k], (*batch)[1].mean[k], 1e-6);
    // Relative 1e-5, plus an absolute 1e-9 for the smallest variances (~1e-6), where a
    // rounding of 1e-7 in the samples is already a relative 1e-5 (once seen: 6.5e-11).
    EXPECT_NEAR((*alone)[0].variance[k], (*batch)[1].variance[k],
                1e-5 * (*batch)[1].variance[k] + 1e-9);
  }
  for (int i = 0; i < 3; ++i) EXPECT_EQ((*again)[i].variance, (*batch)[i].variance);
  // A different scan draws different masks (its spread differs).
  EXPECT_NE((*batch)[0].variance, (*batch)[1].variance);
  // An explicit seed still gives the seeded (per-call) masks instead.
  auto seeded = (*embedder)->Embed(images + pixels, 1, {.samples = 12, .seed = 77});
  ASSERT_TRUE(seeded.ok());
  EXPECT_NE((*seeded)[0].variance, (*alone)[0].variance);
}

TEST(ModelFolderTest, HeadIsWrittenAndOlderFoldersReadAsClassifier) {
  const std::string dir = testing_util::ScratchDir("head_manifest");
  EmbeddingNet net(Config("lite", "projection", 32, 8));
  ASSERT_TRUE(SaveModelFolder(dir, *net, {}).ok());
  auto manifest = ReadManifest(dir);
  ASSERT_TRUE(manifest.ok()) << manifest.status();
  EXPECT_EQ(manifest->info.head, "projection");
  manifest->info.head = "classifier";
  // A manifest without the field (written before heads were selectable) is a classifier.
  ModelManifest old = *manifest;
  ASSERT_TRUE(WriteManifest(dir, old).ok());
  std::string text;
  {
    std::ifstream in(dir + "/model.json");
    text.assign(std::istreambuf_iterator<char>(in), {});
  }
  const auto at = text.find("\"head\"");
  ASSERT_NE(at, std::string::npos);
  const auto end = text.find('\n', at);
  text.erase(at, end - at + 1);
  std::ofstream(dir + "/model.json") << text;
  auto read = ReadManifest(dir);
  ASSERT_TRUE(read.ok()) << read.status() << "\n" << text;
  EXPECT_EQ(read->info.head, "classifier");
}

}  // namespace
}  // namespace radarplace::model
