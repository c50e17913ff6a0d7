// Composite models of real networks (lib/model/composite_embedder.h): the joined families
// and their distances, the folder written by WriteCompositeModel, loading it, and
// `radarplace compose`. The parts that need no network are in composite_layout_test.cc.
#include "lib/model/composite_embedder.h"

#include <cmath>
#include <filesystem>
#include <cstdio>
#include <fstream>
#include <sys/wait.h>

#include <gtest/gtest.h>
#include <torch/torch.h>

#include "lib/model/model_folder.h"
#include "lib/place/distances.h"
#include "tests/common/scratch_dir.h"
#include "tests/model/random_images.h"

namespace radarplace::model {
namespace {

// A tiny trained-looking model folder: a lite network of `width` pixels of `mpp` metres.
std::string MemberFolder(const std::string& name, int width, double mpp, int seed,
                         int query_headings, const std::string& head = "projection") {
  const std::string dir = testing_util::ScratchDir(name);
  torch::manual_seed(seed);
  NetworkConfig c;
  c.backbone = "lite";
  c.width = width;
  c.metres_per_pixel = mpp;
  c.dim = 8;
  c.head = head;
  EmbeddingNet net(c);
  ModelManifest manifest;
  manifest.info.query_headings = query_headings;
  EXPECT_TRUE(SaveModelFolder(dir, *net, manifest).ok());
  return dir;
}

class CompositeEmbedderTest : public ::testing::Test {
 protected:
  void SetUp() override {
    fine_ = MemberFolder("composite-fine", 32, 1.0, 3, 2);
    wide_ = MemberFolder("composite-wide", 32, 2.0, 4, 1);
  }
  // What each member sees of n 64-px composite images: the fine member the centre 32 px,
  // the wide one the whole image averaged 2 × 2.
  static std::pair<std::vector<float>, std::vector<float>> MemberViews(
      const std::vector<float>& images, int n) {
    std::vector<float> centre(n * 32 * 32), whole(n * 32 * 32);
    MemberImages(images.data(), n, 64, {.factor = 1, .offset = 16, .width = 32, .dim = 8},
                 centre.data());
    MemberImages(images.data(), n, 64, {.factor = 2, .offset = 0, .width = 32, .dim = 8},
                 whole.data());
    return {centre, whole};
  }
  std::string fine_, wide_;
};

TEST_F(CompositeEmbedderTest, JoinsTheMembersFamiliesSoKlAddsUp) {
  const std::string out = testing_util::ScratchPath("composite-out");
  auto written = WriteCompositeModel({fine_, wide_}, out);
  ASSERT_TRUE(written.ok()) << written.status();
  auto composite = LoadEmbedder(out, {.threads = 1});
  ASSERT_TRUE(composite.ok()) << composite.status();
  const ModelInfo& info = (*composite)->info();
  EXPECT_EQ(info.backbone, "composite");
  EXPECT_EQ(info.width, 64);
  EXPECT_DOUBLE_EQ(info.metres_per_pixel, 1.0);
  EXPECT_EQ(info.dim, 16);
  EXPECT_EQ(info.query_headings, 2);  // the first member's
  EXPECT_EQ(info.model_id, written->info.model_id);

  auto fine = LoadEmbedder(fine_, {.threads = 1});
  auto wide = LoadEmbedder(wide_, {.threads = 1});
  ASSERT_TRUE(fine.ok() && wide.ok());
  EXPECT_EQ(info.model_id, CompositeModelId({(*fine)->info(), (*wide)->info()}));

  const int n = 3;
  const auto images = RandomImages(n, 64, 9);
  auto joined = (*composite)->Embed(images.data(), n, {.samples = 5});
  ASSERT_TRUE(joined.ok()) << joined.status();
  // What each member makes of its own view of the same scans.
  const auto [centre, whole] = MemberViews(images, n);
  auto a = (*fine)->Embed(centre.data(), n, {.samples = 5});
  auto b = (*wide)->Embed(whole.data(), n, {.samples = 5});
  ASSERT_TRUE(a.ok() && b.ok());
  const float s = 1 / std::sqrt(2.0f);
  for (int i = 0; i < n; ++i) {
    const EmbeddingFamily& j = (*joined)[i];
    ASSERT_EQ(j.mean.size(), 16u);
    ASSERT_EQ(j.variance.size(), 16u);
    ASSERT_EQ(j.deterministic.size(), 16u);
    EXPECT_EQ(j.samples, 5);
    for (int k = 0; k < 8; ++k) {
      EXPECT_FLOAT_EQ(j.mean[k], (*a)[i].mean[k] * s);
      EXPECT_FLOAT_EQ(j.mean[8 + k], (*b)[i].mean[k] * s);
      EXPECT_FLOAT_EQ(j.variance[k], (*a)[i].variance[k] * 0.5f);
      EXPECT_FLOAT_EQ(j.variance[8 + k], (*b)[i].variance[k] * 0.5f);
      EXPECT_FLOAT_EQ(j.deterministic[k], (*a)[i].deterministic[k] * s);
      EXPECT_FLOAT_EQ(j.deterministic[8 + k], (*b)[i].deterministic[k] * s);
    }
    double norm = 0;
    for (float v : j.deterministic) norm += v * v;
    EXPECT_NEAR(norm, 1.0, 1e-5);
  }
  // KL of joined families is the sum of the members' KLs; cosine is their mean.
  const float floor = 1e-9f;
  for (int q = 0; q < n; ++q) {
    for (int p = 0; p < n; ++p) {
      if (p == q) continue;
      const auto& jq = (*joined)[q];
      const auto& jp = (*joined)[p];
      const float joined_kl = place::KlDivergence(jq.mean.data(), jq.variance.data(),
                                                  jp.mean.data(), jp.variance.data(), 16, floor);
      const float sum_kl =
          place::KlDivergence((*a)[q].mean.data(), (*a)[q].variance.data(), (*a)[p].mean.data(),
                              (*a)[p].variance.data(), 8, floor) +
          place::KlDivergence((*b)[q].mean.data(), (*b)[q].variance.data(), (*b)[p].mean.data(),
                              (*b)[p].variance.data(), 8, floor);
      EXPECT_NEAR(joined_kl, sum_kl, 1e-3 * std::abs(sum_kl) + 1e-4);
      const float joined_cos =
          place::CosineDistance(jq.deterministic.data(), jp.deterministic.data(), 16);
      const float mean_cos =
          0.5f * (place::CosineDistance((*a)[q].deterministic.data(),
                                        (*a)[p].deterministic.data(), 8) +
                  place::CosineDistance((*b)[q].deterministic.data(),
                                        (*b)[p].deterministic.data(), 8));
      EXPECT_NEAR(joined_cos, mean_cos, 1e-5);
    }
  }
  // Deterministic-only calls join only the deterministic embeddings.
  auto det = (*composite)->Embed(images.data(), 1, {.deterministic_only = true});
  ASSERT_TRUE(det.ok());
  EXPECT_EQ((*det)[0].deterministic.size(), 16u);
  EXPECT_TRUE((*det)[0].mean.empty());
}

TEST_F(CompositeEmbedderTest, ClosedFormFamiliesAreTheMembersClosedFormsJoined) {
  const std::string out = testing_util::ScratchPath("composite-closed");
  ComposeOptions options;
  options.families = "closed_form";
  auto written = WriteCompositeModel({fine_, wide_}, out, options);
  ASSERT_TRUE(written.ok()) << written.status();
  auto composite = LoadEmbedder(out, {.threads = 1});
  ASSERT_TRUE(composite.ok()) << composite.status();
  EXPECT_EQ((*composite)->info().families, "closed_form");
  auto fine = LoadEmbedder(fine_, {.threads = 1});
  auto wide = LoadEmbedder(wide_, {.threads = 1});
  ASSERT_TRUE(fine.ok() && wide.ok());
  const int n = 2;
  const auto images = RandomImages(n, 64, 12);
  auto joined = (*composite)->Embed(images.data(), n, {});
  ASSERT_TRUE(joined.ok()) << joined.status();
  const auto [centre, whole] = MemberViews(images, n);
  // The members sample by default; asked for closed form, they give what the composite joins.
  auto a = (*fine)->Embed(centre.data(), n, {.closed_form = true});
  auto b = (*wide)->Embed(whole.data(), n, {.closed_form = true});
  ASSERT_TRUE(a.ok() && b.ok());
  for (int i = 0; i < n; ++i) {
    const EmbeddingFamily& j = (*joined)[i];
    EXPECT_EQ(j.samples, 0);
    ASSERT_EQ(j.variance.size(), 16u);
    EXPECT_EQ(j.mean, j.deterministic);
    for (int k = 0; k < 8; ++k) {
      EXPECT_FLOAT_EQ(j.variance[k], (*a)[i].variance[k] * 0.5f);
      EXPECT_FLOAT_EQ(j.variance[8 + k], (*b)[i].variance[k] * 0.5f);
    }
  }
  // A request for T samples still samples every member.
  auto sampled = (*composite)->Embed(images.data(), 1, {.samples = 4});
  ASSERT_TRUE(sampled.ok());
  EXPECT_EQ((*sampled)[0].samples, 4);
  // A member whose head has no closed form is refused by name before anything is written.
  const std::string classifier = MemberFolder("composite-classifier", 32, 2.0, 5, 1, "classifier");
  const std::string refused_out = testing_util::ScratchPath("composite-closed-refused");
  auto refused = WriteCompositeModel({fine_, classifier}, refused_out, options);
  EXPECT_NE(refused.status().message().find("families: closed_form needs every member to have "
                                            "the projection head; member 2"),
            std::string::npos)
      << refused.status();
  EXPECT_FALSE(std::filesystem::exists(refused_out));
}

TEST_F(CompositeEmbedderTest, WritesANewFolderAndNamesWhatIsWrong) {
  const std::string out = testing_util::ScratchPath("composite-errors");
  // A query search the composite's pixels cannot render is refused before anything is written.
  ComposeOptions far;
  far.query_lateral_m = 40;
  auto lateral = WriteCompositeModel({fine_, wide_}, out, far);
  EXPECT_NE(lateral.status().message().find("query_lateral_m: expected 0 or 1..31 pixels"),
            std::string::npos)
      << lateral.status();
  EXPECT_FALSE(std::filesystem::exists(out + "/model.json"));

  ComposeOptions four;
  four.query_headings = 4;
  ASSERT_TRUE(WriteCompositeModel({fine_, wide_}, out, four).ok());
  auto again = WriteCompositeModel({fine_, wide_}, out);
  EXPECT_EQ(again.status().code(), absl::StatusCode::kAlreadyExists) << again.status();
  // A composite cannot be a member.
  const std::string nested = testing_util::ScratchPath("composite-nested");
  auto refused = WriteCompositeModel({out, fine_}, nested);
  EXPECT_NE(refused.status().message().find("must be a single network, got a composite"),
            std::string::npos)
      << refused.status();
  // A member folder without its weights.
  const std::string broken = testing_util::ScratchDir("composite-broken");
  std::filesystem::copy_file(fine_ + "/model.json", broken + "/model.json",
                             std::filesystem::copy_options::overwrite_existing);
  std::filesystem::remove(broken + "/weights.pt");
  const std::string target = testing_util::ScratchPath("composite-broken-out");
  auto missing = WriteCompositeModel({broken, wide_}, target);
  EXPECT_EQ(missing.status().code(), absl::StatusCode::kNotFound) << missing.status();
  EXPECT_NE(missing.status().message().find("weights.pt: missing"), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(target + "/model.json"));

  // A hand-edited manifest that no longer matches its members is named on load.
  {
    std::ifstream in(out + "/model.json");
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const std::string from = "\"width\": 64";
    ASSERT_NE(text.find(from), std::string::npos);
    text.replace(text.find(from), from.size(), "\"width\": 96");
    std::ofstream(out + "/model.json", std::ios::trunc) << text;
  }
  auto mismatch = LoadEmbedder(out, {.threads = 1});
  EXPECT_NE(mismatch.status().message().find("model.json: width: the members make 64, the "
                                             "composite says 96"),
            std::string::npos)
      << mismatch.status();
}

// Replaces the first `from` in DIR/model.json by `to`.
void EditManifest(const std::string& dir, const std::string& from, const std::string& to) {
  std::ifstream in(dir + "/model.json");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_NE(text.find(from), std::string::npos) << from;
  text.replace(text.find(from), from.size(), to);
  std::ofstream(dir + "/model.json", std::ios::trunc) << text;
}

TEST_F(CompositeEmbedderTest, LoadingNamesWhatIsWrong) {
  // An existing empty folder is a fine destination; nothing ".partial" is left behind.
  const std::string good = testing_util::ScratchDir("composite-good");
  ASSERT_TRUE(WriteCompositeModel({fine_, wide_}, good).ok());
  EXPECT_FALSE(std::filesystem::exists(good + ".partial"));
  auto copy = [&](const std::string& name) {
    const std::string dir = testing_util::ScratchPath(name);
    std::filesystem::copy(good, dir, std::filesystem::copy_options::recursive);
    return dir;
  };
  struct Case {
    std::string from, to, expected;
  };
  for (const Case& c : std::vector<Case>{
           {"\"dim\": 16", "\"dim\": 17", "dim: the members make 16, the composite says 17"},
           {"\"model_id\": \"", "\"model_id\": \"0", "model_id: the members make "},
           {"\"metres_per_pixel\": 1.0,\n  \"model_id",
            "\"metres_per_pixel\": 0.5,\n  \"model_id",
            "metres_per_pixel: the members make 1, the composite says 0.5"},
           {"\"members\": [\n    \"member-1\",\n    \"member-2\"\n  ]", "\"members\": \"member-1\"",
            "field 'members' has the wrong type"},
       }) {
    const std::string dir = copy("composite-edit");
    EditManifest(dir, c.from, c.to);
    auto loaded = LoadEmbedder(dir, {.threads = 1});
    EXPECT_NE(loaded.status().message().find(c.expected), std::string::npos)
        << c.to << ": " << loaded.status();
  }
  // A member folder gone.
  const std::string missing = copy("composite-missing");
  std::filesystem::remove_all(missing + "/member-2");
  auto gone = LoadEmbedder(missing, {.threads = 1});
  EXPECT_NE(gone.status().message().find("member-2/model.json: cannot open"), std::string::npos)
      << gone.status();
  // A composite as a member, put there by hand.
  const std::string nested = copy("composite-nested-load");
  std::filesystem::remove_all(nested + "/member-1");
  std::filesystem::copy(good, nested + "/member-1", std::filesystem::copy_options::recursive);
  auto refused = LoadEmbedder(nested, {.threads = 1});
  EXPECT_NE(refused.status().message().find(
                "member-1: a composite's member must be a single network, got a composite"),
            std::string::npos)
      << refused.status();
  // A refused write leaves neither the folder nor its partial copy.
  const std::string none = testing_util::ScratchPath("composite-none");
  EXPECT_FALSE(WriteCompositeModel({fine_, fine_}, none).ok());
  EXPECT_FALSE(std::filesystem::exists(none));
  EXPECT_FALSE(std::filesystem::exists(none + ".partial"));
}

// `radarplace compose` end to end: its usage errors and the folder it writes.
std::string RunCompose(const std::string& args, int* exit_code) {
  const std::string cli = std::string(RADARPLACE_BINARY_DIR) + "/cli/radarplace";
  FILE* p = popen((cli + " compose " + args + " 2>&1").c_str(), "r");
  EXPECT_NE(p, nullptr);
  std::string text;
  char buf[512];
  while (size_t n = fread(buf, 1, sizeof buf, p)) text.append(buf, n);
  *exit_code = WEXITSTATUS(pclose(p));
  return text;
}

TEST_F(CompositeEmbedderTest, ComposeCommandWritesAFolderEveryToolLoads) {
  const std::string out = testing_util::ScratchPath("composite-cli");
  int code = 0;
  for (const auto& [args, named] : std::vector<std::pair<std::string, std::string>>{
           {"--members " + fine_ + " --out " + out, "--members: expected at least 2"},
           {"--members " + fine_ + " " + wide_ + " --out " + out + " --query-headings 3",
            "--query-headings: expected 1, 2 or 4, got 3"},
           {"--members " + fine_ + " " + wide_ + " --out " + out + " --query-lateral wide",
            "--query-lateral: expected metres, got wide"},
       }) {
    const std::string text = RunCompose(args, &code);
    EXPECT_EQ(code, 2) << args << ": " << text;
    EXPECT_NE(text.find(named), std::string::npos) << text;
  }
  EXPECT_FALSE(std::filesystem::exists(out));
  const std::string text = RunCompose("--members " + fine_ + " " + wide_ + " --out " + out, &code);
  ASSERT_EQ(code, 0) << text;
  EXPECT_NE(text.find("input:      64 x 64 pixels of 1 m"), std::string::npos) << text;
  EXPECT_NE(text.find("dimensions: 16"), std::string::npos) << text;
  auto loaded = LoadEmbedder(out, {.threads = 1});
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  // A second compose into the same folder is refused and leaves it as it was.
  const std::string again = RunCompose("--members " + fine_ + " " + wide_ + " --out " + out, &code);
  EXPECT_EQ(code, 1);
  EXPECT_NE(again.find("exists and is not empty"), std::string::npos) << again;
  EXPECT_TRUE(LoadEmbedder(out, {.threads = 1}).ok());
  // So is a destination that is a file, even an empty one, which stays as it was.
  const std::string file = out + "-file";
  { std::ofstream touch(file); }
  const std::string onto_file =
      RunCompose("--members " + fine_ + " " + wide_ + " --out " + file, &code);
  EXPECT_EQ(code, 1);
  EXPECT_NE(onto_file.find(file + ": is a file"), std::string::npos) << onto_file;
  EXPECT_TRUE(std::filesystem::is_regular_file(file));
  EXPECT_FALSE(std::filesystem::exists(file + ".partial"));
}

}  // namespace
}  // namespace radarplace::model
