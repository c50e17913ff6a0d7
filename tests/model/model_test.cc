// Networks, model folders and the Embedder (lib/model). Tiny inputs keep it fast.
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <thread>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "lib/model/embedder.h"
#include "lib/model/model_folder.h"
#include "lib/model/model_manifest.h"
#include "lib/model/networks.h"
#include "tests/common/scratch_dir.h"
#include "tests/model/random_images.h"

namespace radarplace::model {
namespace {

std::string TempDir(const std::string& name) { return radarplace::testing_util::ScratchDir(name); }

NetworkConfig Tiny(const std::string& backbone, int width = 32, int dim = 16) {
  NetworkConfig c;
  c.backbone = backbone;
  c.width = width;
  c.dim = dim;
  return c;
}

TEST(NetworksTest, Vgg19TrunkMatchesTorchvisionCountsAndShapes) {
  // torchvision.models.vgg19 with features[0] = Conv2d(1, 64, 3): 20,023,232 trunk
  // parameters (20,024,384 with 3 channels), avgpool output 512×7×7.
  EmbeddingNet net(Tiny("vgg19", 64, 8));
  EXPECT_EQ(TrunkParameterCount(*net), 20023232);
  EXPECT_EQ(net->feature_dim(), 25088);
  auto params = net->named_parameters();
  EXPECT_THAT(params["features.0.weight"].sizes(), testing::ElementsAre(64, 1, 3, 3));
  EXPECT_THAT(params["features.34.weight"].sizes(), testing::ElementsAre(512, 512, 3, 3));
  EXPECT_THAT(params["classifier.0.weight"].sizes(), testing::ElementsAre(8, 25088));
  EXPECT_THAT(params["classifier.3.weight"].sizes(), testing::ElementsAre(8, 8));
  torch::NoGradGuard no_grad;
  EXPECT_THAT(net->Trunk(torch::rand({1, 1, 64, 64})).sizes(), testing::ElementsAre(1, 25088));
}

TEST(NetworksTest, ResNet152TrunkMatchesTorchvisionCounts) {
  // torchvision.models.resnet152 with conv1 = Conv2d(1, 64, 7, 2, 3, bias=False):
  // 58,137,536 parameters before fc; 465 buffers holding 151,579 numbers.
  EmbeddingNet net(Tiny("resnet152", 64, 8));
  EXPECT_EQ(TrunkParameterCount(*net), 58137536);
  int64_t buffer_numbers = 0;
  for (const auto& b : net->named_buffers()) buffer_numbers += b.value().numel();
  EXPECT_EQ(net->named_buffers().size(), 465u);
  EXPECT_EQ(buffer_numbers, 151579);
  auto params = net->named_parameters();
  EXPECT_TRUE(params.contains("layer3.35.conv2.weight"));
  EXPECT_TRUE(params.contains("layer2.0.downsample.1.weight"));
  EXPECT_TRUE(net->named_buffers().contains("layer4.2.bn3.num_batches_tracked"));
  net->eval();
  torch::NoGradGuard no_grad;
  EXPECT_THAT(net->Trunk(torch::rand({1, 1, 64, 64})).sizes(), testing::ElementsAre(1, 2048));
}

TEST(NetworksTest, LiteOutputIsUnitLengthAndDropoutFollowsFlag) {
  EmbeddingNet net(Tiny("lite", 128, 32));
  EXPECT_EQ(net->feature_dim(), 2048);
  torch::NoGradGuard no_grad;
  auto x = torch::rand({3, 1, 128, 128});
  auto det1 = net->forward(x, false);
  auto det2 = net->forward(x, false);
  EXPECT_THAT(det1.sizes(), testing::ElementsAre(3, 32));
  EXPECT_TRUE(torch::allclose(det1.norm(2, {1}), torch::ones({3}), 1e-5, 1e-5));
  EXPECT_TRUE(torch::equal(det1, det2));
  auto stoch = net->forward(x, true);
  EXPECT_FALSE(torch::allclose(det1, stoch));
}

TEST(NetworksTest, SeededDropoutIsReproducible) {
  auto x = torch::ones({4, 100});
  auto a = FunctionalDropout(x, 0.5, true, at::make_generator<at::CPUGeneratorImpl>(7));
  auto b = FunctionalDropout(x, 0.5, true, at::make_generator<at::CPUGeneratorImpl>(7));
  EXPECT_TRUE(torch::equal(a, b));
  // Inverted dropout: kept entries scaled by 1/(1-p), roughly half kept.
  EXPECT_TRUE(torch::all((a == 0) | (a == 2)).item<bool>());
  const double kept = (a > 0).sum().item<double>() / 400.0;
  EXPECT_GT(kept, 0.35);
  EXPECT_LT(kept, 0.65);
  EXPECT_TRUE(torch::equal(FunctionalDropout(x, 0.5, false, std::nullopt), x));
}

TEST(NetworksTest, DropoutMaskKeepsOneMinusPAndDependsOnlyOnTheSeed) {
  for (double p : {0.1, 0.5, 0.9}) {
    const auto mask = DropoutMask({1000, 1000}, p, 42);
    const double kept = (mask > 0).sum().item<double>() / 1e6;
    EXPECT_NEAR(kept, 1.0 - p, 0.002) << "p=" << p;  // 4 standard errors at p=0.5: 0.002
    EXPECT_TRUE(torch::all((mask == 0) | (mask == static_cast<float>(1.0 / (1.0 - p))))
                    .item<bool>());
    // Inverted dropout keeps the mean: E[mask] = 1.
    EXPECT_NEAR(mask.mean().item<double>(), 1.0, 0.01 * (1.0 / (1.0 - p))) << "p=" << p;
  }
  const int threads = torch::get_num_threads();
  torch::set_num_threads(1);
  const auto one = DropoutMask({300, 700}, 0.5, 9);
  torch::set_num_threads(2);
  const auto two = DropoutMask({300, 700}, 0.5, 9);
  torch::set_num_threads(threads);
  EXPECT_TRUE(torch::equal(one, two));
  EXPECT_FALSE(torch::equal(one, DropoutMask({300, 700}, 0.5, 10)));
  // Neighbouring entries and rows are not correlated: the two halves of a row agree about
  // as often as chance (p = 0.5: half the time).
  const auto a = one.slice(1, 0, 350) > 0, b = one.slice(1, 350, 700) > 0;
  EXPECT_NEAR((a == b).to(torch::kFloat).mean().item<double>(), 0.5, 0.01);
}

TEST(NetworksTest, GlobalDropoutFollowsManualSeed) {
  const auto x = torch::ones({8, 64});
  torch::manual_seed(5);
  const auto a = FunctionalDropout(x, 0.3, true, std::nullopt);
  torch::manual_seed(5);
  const auto b = FunctionalDropout(x, 0.3, true, std::nullopt);
  EXPECT_TRUE(torch::equal(a, b));
  EXPECT_FALSE(torch::equal(a, FunctionalDropout(x, 0.3, true, std::nullopt)));
}

TEST(ModelFolderTest, SaveLoadGivesIdenticalDeterministicEmbeddings) {
  const std::string dir = TempDir("roundtrip");
  EmbeddingNet net(Tiny("lite", 32, 16));
  ModelManifest manifest;
  manifest.info.strategy = "vTR2";
  manifest.training_json = R"({"forays": ["a"], "epochs": 1})";
  auto saved = SaveModelFolder(dir, *net, manifest);
  ASSERT_TRUE(saved.ok()) << saved.status();
  EXPECT_EQ(saved->info.model_id.size(), 16u);

  auto embedder = LoadEmbedder(dir, {.device = "cpu", .threads = 2});
  ASSERT_TRUE(embedder.ok()) << embedder.status();
  EXPECT_EQ((*embedder)->info().model_id, saved->info.model_id);
  EXPECT_EQ((*embedder)->info().strategy, "vTR2");
  EXPECT_EQ((*embedder)->info().dim, 16);

  const auto images = RandomImages(5, 32, 3);
  auto families = (*embedder)->Embed(images.data(), 5, {.samples = 6, .seed = 11});
  ASSERT_TRUE(families.ok()) << families.status();
  net->eval();
  torch::NoGradGuard no_grad;
  auto expected = net->forward(torch::from_blob(const_cast<float*>(images.data()),
                                                {5, 1, 32, 32}), false);
  for (int i = 0; i < 5; ++i) {
    const auto& f = (*families)[i];
    ASSERT_EQ(f.deterministic.size(), 16u);
    ASSERT_EQ(f.mean.size(), 16u);
    ASSERT_EQ(f.variance.size(), 16u);
    EXPECT_EQ(f.samples, 6);
    for (int k = 0; k < 16; ++k) {
      EXPECT_EQ(f.deterministic[k], expected[i][k].item<float>());
      EXPECT_GE(f.variance[k], 0.f);
    }
  }
  // Re-saving the loaded weights hashes to the same id.
  auto again = LoadNativeNetwork(dir, *ReadManifest(dir));
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(NativeModelId(**again), saved->info.model_id);
}

// The id covers what a scan embeds to: the weights and the network fields. A folder
// edited after it was written is refused on load, naming both ids; the serving fields
// may change; and one set of weights at another pixel size is another model whose
// dropout masks are nonetheless the same.
TEST(ModelFolderTest, IdCoversTheNetworkAndAnEditedFolderIsRefused) {
  const std::string dir = TempDir("edited");
  EmbeddingNet net(Tiny("lite", 32, 16));
  ASSERT_TRUE(SaveModelFolder(dir, *net, {}).ok());
  const ModelManifest written = *ReadManifest(dir);
  ASSERT_TRUE(LoadEmbedder(dir, {.threads = 1}).ok());
  auto refused = [&](ModelManifest edited) {
    EXPECT_TRUE(WriteManifest(dir, edited).ok());
    auto loaded = LoadEmbedder(dir, {.threads = 1});
    EXPECT_FALSE(loaded.ok());
    return std::string(loaded.status().message());
  };
  ModelManifest m = written;
  m.info.metres_per_pixel = 2.0;
  EXPECT_THAT(refused(m), testing::HasSubstr(dir + "/model.json: model_id " +
                                             written.info.model_id + " is not this folder's"));
  m = written;
  m.info.dropout = 0.3;
  EXPECT_THAT(refused(m), testing::HasSubstr("is not this folder's"));
  m = written;
  m.info.head = written.info.head == "projection" ? "classifier" : "projection";
  EXPECT_THAT(refused(m), testing::HasSubstr("is not this folder's"));
  // Another network's weights under this model.json.
  EmbeddingNet other(Tiny("lite", 32, 16));
  ASSERT_TRUE(SaveWeights(*other, dir + "/weights.pt").ok());
  EXPECT_THAT(refused(written), testing::HasSubstr("is not this folder's"));
  ASSERT_TRUE(SaveWeights(*net, dir + "/weights.pt").ok());
  // Serving fields are not the network: changing them keeps the model.
  m = written;
  m.info.query_headings = 2;
  m.info.default_samples = 7;
  ASSERT_TRUE(WriteManifest(dir, m).ok());
  ASSERT_TRUE(LoadEmbedder(dir, {.threads = 1}).ok());

  // The same weights saved for 2 m pixels: another id, the same masks and so the same
  // families of the same image (the pixel size does not enter the network's arithmetic).
  NetworkConfig coarse = Tiny("lite", 32, 16);
  coarse.metres_per_pixel = 2.0;
  EmbeddingNet twin(coarse);
  ASSERT_TRUE(SaveWeights(*net, dir + "/copy.pt").ok());
  ASSERT_TRUE(LoadWeights(*twin, dir + "/copy.pt").ok());
  const std::string twin_dir = TempDir("edited_twin");
  auto twin_saved = SaveModelFolder(twin_dir, *twin, {});
  ASSERT_TRUE(twin_saved.ok()) << twin_saved.status();
  EXPECT_NE(twin_saved->info.model_id, written.info.model_id);
  EXPECT_EQ(WeightsHash(*twin), WeightsHash(*net));
  auto a = LoadEmbedder(dir, {.threads = 1});
  auto b = LoadEmbedder(twin_dir, {.threads = 1});
  ASSERT_TRUE(a.ok() && b.ok());
  const auto images = RandomImages(1, 32, 9);
  auto fa = (*a)->Embed(images.data(), 1, {.samples = 8});
  auto fb = (*b)->Embed(images.data(), 1, {.samples = 8});
  ASSERT_TRUE(fa.ok() && fb.ok());
  EXPECT_EQ((*fa)[0].variance, (*fb)[0].variance);
  EXPECT_EQ((*fa)[0].mean, (*fb)[0].mean);
}

TEST(EmbedderTest, FamiliesAreSeededAndSpreadAndThreadSafe) {
  const std::string dir = TempDir("family");
  EmbeddingNet net(Tiny("lite", 32, 16));
  ASSERT_TRUE(SaveModelFolder(dir, *net, {}).ok());
  auto embedder = LoadEmbedder(dir, {.threads = 1});
  ASSERT_TRUE(embedder.ok()) << embedder.status();
  const auto images = RandomImages(3, 32, 5);
  auto reference = (*embedder)->Embed(images.data(), 3, {.samples = 24, .seed = 9});
  ASSERT_TRUE(reference.ok());
  double total_variance = 0;
  for (float v : (*reference)[0].variance) total_variance += v;
  EXPECT_GT(total_variance, 1e-6);  // dropout really samples different embeddings
  {
    // The family is the mean and population variance of T head samples drawn from the
    // trunk features computed once (same seed ⇒ same masks).
    net->eval();
    torch::NoGradGuard no_grad;
    auto x = torch::from_blob(const_cast<float*>(images.data()), {3, 1, 32, 32});
    auto hidden = net->HeadPre(net->Trunk(x)).repeat_interleave(24, 0);
    auto samples = net->HeadPost(hidden, true, at::make_generator<at::CPUGeneratorImpl>(9))
                       .view({3, 24, 16});
    auto mean = samples.mean(1);
    auto var = samples.var(1, /*unbiased=*/false);
    for (int i = 0; i < 3; ++i) {
      for (int k = 0; k < 16; ++k) {
        EXPECT_NEAR((*reference)[i].mean[k], mean[i][k].item<float>(), 1e-5);
        EXPECT_NEAR((*reference)[i].variance[k], var[i][k].item<float>(), 1e-5);
      }
    }
  }

  std::vector<std::thread> threads;
  std::vector<std::vector<EmbeddingFamily>> results(4);
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      results[t] = *(*embedder)->Embed(images.data(), 3, {.samples = 24, .seed = 9});
    });
  }
  for (auto& t : threads) t.join();
  for (const auto& r : results) {
    for (int i = 0; i < 3; ++i) {
      EXPECT_EQ(r[i].mean, (*reference)[i].mean);
      EXPECT_EQ(r[i].variance, (*reference)[i].variance);
      EXPECT_EQ(r[i].deterministic, (*reference)[i].deterministic);
    }
  }
  auto det_only = (*embedder)->Embed(images.data(), 3, {.deterministic_only = true});
  ASSERT_TRUE(det_only.ok());
  EXPECT_TRUE((*det_only)[1].mean.empty());
  EXPECT_EQ((*det_only)[1].deterministic, (*reference)[1].deterministic);
  EXPECT_FALSE((*embedder)->Embed(nullptr, 2, {}).ok());
}

TEST(ModelFolderTest, ErrorsNameTheFileAndField) {
  const std::string dir = TempDir("errors");
  auto missing = LoadEmbedder(dir);
  ASSERT_FALSE(missing.ok());
  EXPECT_THAT(std::string(missing.status().message()), testing::HasSubstr("model.json"));

  std::ofstream(dir + "/model.json") << R"({"format_version": 1, "runtime": "native",
      "weights": "weights.pt", "model_id": "x", "backbone": "lite", "width": 32,
      "metres_per_pixel": 1.0, "dropout": 0.5})";
  auto no_dim = LoadEmbedder(dir);
  ASSERT_FALSE(no_dim.ok());
  EXPECT_THAT(std::string(no_dim.status().message()), testing::HasSubstr("'dim'"));

  // A state dict of another architecture is refused, naming the tensor.
  EmbeddingNet net(Tiny("lite", 32, 16));
  ASSERT_TRUE(SaveModelFolder(dir, *net, {}).ok());
  auto manifest = *ReadManifest(dir);
  manifest.info.dim = 8;
  ASSERT_TRUE(WriteManifest(dir, manifest).ok());
  auto wrong = LoadEmbedder(dir);
  ASSERT_FALSE(wrong.ok());
  EXPECT_THAT(std::string(wrong.status().message()), testing::HasSubstr("classifier.0.weight"));
  EXPECT_FALSE(LoadEmbedder(dir, {.device = "tpu"}).ok());
}

TEST(ModelFolderTest, QuerySearchRoundTripsAndOldFoldersSearchAsDriven) {
  const std::string dir = TempDir("query_search");
  EmbeddingNet net(Tiny("lite", 32, 16));
  ModelManifest manifest;
  manifest.info.query_headings = 2;
  manifest.info.query_lateral_m = 3.5;
  ASSERT_TRUE(SaveModelFolder(dir, *net, manifest).ok());
  auto read = ReadManifest(dir);
  ASSERT_TRUE(read.ok()) << read.status();
  EXPECT_EQ(read->info.query_headings, 2);
  EXPECT_DOUBLE_EQ(read->info.query_lateral_m, 3.5);

  // A folder written before lateral search: none.
  std::ifstream in(dir + "/model.json");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const size_t at = text.find("\"query_lateral_m\"");
  ASSERT_NE(at, std::string::npos);
  const std::string old = text.substr(0, at) + text.substr(text.find(',', at) + 1);
  std::ofstream(dir + "/model.json") << old;
  read = ReadManifest(dir);
  ASSERT_TRUE(read.ok()) << read.status();
  EXPECT_EQ(read->info.query_lateral_m, 0.0);

  // Out of range for a 32-pixel image of 1 m: refused, naming the file and the field.
  ModelManifest written = *read;  // the folder's own width (32) and resolution (1 m)
  ASSERT_EQ(written.info.width, 32);
  for (double bad : {-1.0, 0.2, 16.0}) {
    written.info.query_lateral_m = bad;
    ASSERT_TRUE(WriteManifest(dir, written).ok());
    auto refused = ReadManifest(dir);
    ASSERT_FALSE(refused.ok()) << bad;
    EXPECT_THAT(std::string(refused.status().message()), testing::HasSubstr("model.json"));
    EXPECT_THAT(std::string(refused.status().message()),
                testing::HasSubstr("query_lateral_m expected 0 or 1..15 pixels"));
  }
}

// C++ → Python (torch.load of weights.pt, strict load_state_dict, torch.jit.script)
// → C++ (TorchScript runtime): deterministic embeddings agree.
class PythonInteropTest : public testing::TestWithParam<std::pair<const char*, const char*>> {};

TEST_P(PythonInteropTest, ScriptedExportRoundTrip) {
  if (std::system("/usr/bin/python3 -c 'import torch, torchvision' 2>/dev/null") != 0) {
    GTEST_SKIP() << "Debian python3-torch not available";
  }
  const auto [backbone, head] = GetParam();
  const std::string name = std::string(backbone) + "_" + head;
  const std::string src = TempDir("py_src_" + name);
  const std::string dst = TempDir("py_dst_" + name);
  NetworkConfig config = Tiny(backbone, 32, 16);
  config.head = head;
  EmbeddingNet net(config);
  ASSERT_TRUE(SaveModelFolder(src, *net, {}).ok());
  const std::string cmd = std::string("/usr/bin/python3 ") + RADARPLACE_SOURCE_DIR +
                          "/python/export_torchscript.py " + src + " " + dst + " >/dev/null";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  auto native = LoadEmbedder(src);
  auto scripted = LoadEmbedder(dst);
  ASSERT_TRUE(native.ok()) << native.status();
  ASSERT_TRUE(scripted.ok()) << scripted.status();
  const auto images = RandomImages(2, 32, 8);
  auto a = (*native)->Embed(images.data(), 2, {.samples = 4});
  auto b = (*scripted)->Embed(images.data(), 2, {.samples = 4});
  ASSERT_TRUE(a.ok() && b.ok()) << b.status();
  for (int i = 0; i < 2; ++i) {
    ASSERT_EQ((*b)[i].deterministic.size(), 16u);
    ASSERT_EQ((*b)[i].mean.size(), 16u);
    for (int k = 0; k < 16; ++k) {
      EXPECT_NEAR((*a)[i].deterministic[k], (*b)[i].deterministic[k], 1e-5);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Backbones, PythonInteropTest,
                         testing::Values(std::make_pair("lite", "classifier"),
                                         std::make_pair("ring", "projection")));

}  // namespace
}  // namespace radarplace::model
