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

TEST(HeadTest, ClosedFormVarianceIsWhatManyDropoutSamplesEstimate) {
  torch::manual_seed(3);
  EmbeddingNet net(Config("lite", "projection", 32, 64));  // dropout 0.2
  net->eval();
  torch::NoGradGuard no_grad;
  const auto hidden = net->HeadPre(net->Trunk(BlobImages(2, 32, 5)));
  const auto exact = net->ClosedFormVariance(hidden);
  ASSERT_EQ(exact.sizes(), (std::vector<int64_t>{2, 64}));

  // The algebra: the diagonal of J Σ Jᵀ built from whole matrices.
  const double c = 0.2 / 0.8;
  const auto& w = net->named_parameters()["classifier.3.weight"];
  const auto& b = net->named_parameters()["classifier.3.bias"];
  for (int i = 0; i < 2; ++i) {
    const auto h = hidden[i].to(torch::kFloat64);
    const auto w64 = w.to(torch::kFloat64);
    const auto z = torch::matmul(w64, h) + b.to(torch::kFloat64);
    const auto y = z / z.norm();
    const auto jacobian = (torch::eye(64, torch::kFloat64) - torch::outer(y, y)) / z.norm();
    const auto sigma = torch::matmul(w64 * (h * h).unsqueeze(0), w64.t()) * c;
    const auto want = torch::matmul(torch::matmul(jacobian, sigma), jacobian.t()).diagonal();
    EXPECT_LT(((exact[i].to(torch::kFloat64) - want).abs() / want).max().item<double>(), 1e-4);
  }

  // The meaning: 40,000 dropout samples per image. Their estimate is within about 1 %
  // (one mask drives every output, so the dimensions' errors do not average out), and
  // the form is first order in the dropout noise: this untrained head's samples spread
  // over 0.2 of the unit sphere's radius, where the normalisation shrinks them by about
  // 2 % more. A wrong factor for the mask's variance (p instead of p/(1−p)) is 20 % off.
  const int t = 40000;
  const auto samples = net->HeadPost(hidden.repeat_interleave(t, 0), true,
                                     at::make_generator<at::CPUGeneratorImpl>(11));
  const auto sampled = samples.view({2, t, -1}).var(1, /*unbiased=*/false);
  const auto relative = (exact - sampled).abs() / sampled;
  EXPECT_LT(relative.mean().item<double>(), 0.05);
  EXPECT_LT(relative.max().item<double>(), 0.15);
  EXPECT_LT(((exact.sum(1) - sampled.sum(1)).abs() / sampled.sum(1)).max().item<double>(), 0.04);

  // The classifier head has a second dropout after a ReLU: no closed form is offered.
  EmbeddingNet classifier(Config("lite", "classifier", 32, 64));
  EXPECT_THROW(classifier->ClosedFormVariance(classifier->HeadPre(classifier->Trunk(
                   BlobImages(1, 32, 5)))),
               c10::Error);
}

TEST(EmbedderTest, ClosedFormFamiliesAreExactRepeatableAndTheModelsDefaultWhenAsked) {
  const std::string dir = testing_util::ScratchDir("closed_form");
  torch::manual_seed(4);
  EmbeddingNet net(Config("lite", "projection", 32, 16));
  ModelManifest manifest;
  manifest.info.families = "closed_form";
  ASSERT_TRUE(SaveModelFolder(dir, *net, manifest).ok());
  auto embedder = LoadEmbedder(dir, {.threads = 1});
  ASSERT_TRUE(embedder.ok()) << embedder.status();
  EXPECT_EQ((*embedder)->info().families, "closed_form");
  const auto t = BlobImages(3, 32, 6).contiguous();
  auto families = (*embedder)->Embed(t.data_ptr<float>(), 3, {});
  ASSERT_TRUE(families.ok()) << families.status();
  torch::Tensor expected;
  {
    torch::NoGradGuard no_grad;
    net->eval();
    expected = net->ClosedFormVariance(net->HeadPre(net->Trunk(t)));
  }
  for (int i = 0; i < 3; ++i) {
    const EmbeddingFamily& f = (*families)[i];
    EXPECT_EQ(f.samples, 0);
    EXPECT_EQ(f.mean, f.deterministic);
    ASSERT_EQ(f.variance.size(), 16u);
    for (int k = 0; k < 16; ++k) {
      EXPECT_NEAR(f.variance[k], expected[i][k].item<float>(), 1e-6 * expected[i][k].item<float>() + 1e-12);
      EXPECT_GT(f.variance[k], 0.f);
    }
  }
  auto again = (*embedder)->Embed(t.data_ptr<float>() + 32 * 32, 1, {});
  ASSERT_TRUE(again.ok());
  for (int k = 0; k < 16; ++k) {
    EXPECT_NEAR((*again)[0].variance[k], (*families)[1].variance[k],
                1e-5 * (*families)[1].variance[k] + 1e-12);
  }
  // Asking for T samples still samples; closed form with samples is refused.
  auto sampled = (*embedder)->Embed(t.data_ptr<float>(), 1, {.samples = 8});
  ASSERT_TRUE(sampled.ok());
  EXPECT_EQ((*sampled)[0].samples, 8);
  EXPECT_NE((*sampled)[0].variance, (*families)[0].variance);
  auto both = (*embedder)->Embed(t.data_ptr<float>(), 1, {.samples = 8, .closed_form = true});
  EXPECT_EQ(both.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(both.status().message().find("expected samples 0, got 8"), std::string::npos)
      << both.status();

  // A classifier-head model cannot declare closed-form families, nor be asked for them.
  const std::string classifier_dir = testing_util::ScratchDir("closed_form_classifier");
  EmbeddingNet classifier(Config("lite", "classifier", 32, 16));
  ASSERT_TRUE(SaveModelFolder(classifier_dir, *classifier, manifest).ok());
  auto refused = ReadManifest(classifier_dir);
  EXPECT_NE(refused.status().message().find("model.json: families closed_form needs a native "
                                            "network with the projection head"),
            std::string::npos)
      << refused.status();
  manifest.info.families = "sampled";
  ASSERT_TRUE(SaveModelFolder(classifier_dir, *classifier, manifest).ok());
  auto loaded = LoadEmbedder(classifier_dir, {.threads = 1});
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  auto asked = (*loaded)->Embed(t.data_ptr<float>(), 1, {.closed_form = true});
  EXPECT_EQ(asked.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_NE(asked.status().message().find("need the projection head, got head classifier"),
            std::string::npos)
      << asked.status();
  // An unknown kind is refused by name.
  manifest.info.families = "exact";
  ASSERT_TRUE(SaveModelFolder(classifier_dir, *classifier, manifest).ok());
  EXPECT_NE(ReadManifest(classifier_dir).status().message().find(
                "families expected sampled or closed_form, got exact"),
            std::string::npos);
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

TEST(ModelFolderTest, HeadIsWrittenAndOlderFoldersReadAsClassifierThatSamples) {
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
  // Nor one without "families" (written before closed-form families): it samples.
  const auto families_at = text.find("\"families\"");
  ASSERT_NE(families_at, std::string::npos);
  text.erase(families_at, text.find('\n', families_at) - families_at + 1);
  std::ofstream(dir + "/model.json") << text;
  auto read = ReadManifest(dir);
  ASSERT_TRUE(read.ok()) << read.status() << "\n" << text;
  EXPECT_EQ(read->info.head, "classifier");
  EXPECT_EQ(read->info.families, "sampled");
}

}  // namespace
}  // namespace radarplace::model
