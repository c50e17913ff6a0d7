// The shipped default model (models/default, a composite of a 1 m/px and a 2 m/px
// network): its manifests, ids and weights load, and it reproduces the Recall@1 its card
// records on a small simulated world.
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "lib/eval/run_method.h"
#include "lib/model/composite_embedder.h"
#include "lib/model/default_model.h"
#include "lib/model/embedder.h"
#include "lib/model/model_folder.h"
#include "lib/model/model_manifest.h"
#include "lib/sim/scenario.h"
#include "tests/common/scratch_dir.h"

namespace radarplace {
namespace {

const std::string kModelDir = std::string(RADARPLACE_SOURCE_DIR) + "/models/default";

nlohmann::json Card() {
  std::ifstream in(kModelDir + "/card.json");
  return nlohmann::json::parse(in);
}

TEST(ShippedModelTest, IsTheDefaultAndItsIdIsItsWeights) {
  unsetenv("RADARPLACE_MODEL_DIR");
  EXPECT_EQ(model::DefaultModelDir(), kModelDir);
  auto manifest = model::ReadManifest(kModelDir);
  ASSERT_TRUE(manifest.ok()) << manifest.status();
  // A composite of two scales: each member's id is the hash of its weights and network
  // fields, and the composite's id is the hash of its members' ids.
  ASSERT_EQ(manifest->runtime, "composite");
  ASSERT_EQ(manifest->members.size(), 2u);
  std::vector<model::ModelInfo> members;
  for (const std::string& name : manifest->members) {
    const std::string dir = kModelDir + "/" + name;
    auto member = model::ReadManifest(dir);
    ASSERT_TRUE(member.ok()) << member.status();
    auto net = model::LoadNativeNetwork(dir, *member);
    ASSERT_TRUE(net.ok()) << net.status();
    EXPECT_EQ(model::NativeModelId(**net), member->info.model_id) << name;
    members.push_back(member->info);
  }
  EXPECT_DOUBLE_EQ(members[0].metres_per_pixel, 1.0);
  EXPECT_DOUBLE_EQ(members[1].metres_per_pixel, 2.0);
  EXPECT_EQ(model::CompositeModelId(members), manifest->info.model_id);
  EXPECT_EQ(Card().at("model_id").get<std::string>(), manifest->info.model_id);
  auto embedder = model::LoadEmbedder(kModelDir, {.threads = 1});
  ASSERT_TRUE(embedder.ok()) << embedder.status();
  EXPECT_EQ((*embedder)->info().width, 256);
  EXPECT_EQ((*embedder)->info().dim, members[0].dim + members[1].dim);
}

TEST(ShippedModelTest, ReproducesTheRecallItsCardRecords) {
  const nlohmann::json card = Card();
  const auto& check = card.at("check");
  const std::string world = testing_util::ScratchPath("check_world");
  sim::SimulationOptions options;
  options.out_dir = world;
  options.preset = *sim::PresetByName(check.at("preset").get<std::string>());
  options.seed = check.at("seed").get<uint64_t>();
  options.show_progress = false;
  ASSERT_TRUE(sim::Simulate(options).ok());
  auto map = radar::Foray::Open(world + "/map");
  auto query = radar::Foray::Open(world + "/query");
  ASSERT_TRUE(map.ok() && query.ok());
  auto embedder = model::LoadEmbedder(kModelDir, {.threads = 2});
  ASSERT_TRUE(embedder.ok()) << embedder.status();
  eval::EmbedForayOptions embed;
  embed.show_progress = false;
  embed.search = eval::ServedQuerySearch((*embedder)->info());  // as `radarplace eval` searches
  auto results = eval::EvaluateModel(*map, *query, **embedder,
                                     {{place::Metric::kCosine, "cosine"}, {place::Metric::kKl, "kl"}},
                                     embed, eval::EvalOptions{});
  ASSERT_TRUE(results.ok()) << results.status();
  // Recorded from `radarplace eval` with 4 decimals. The AUC moves with any change to
  // the weights or the pipeline, even where Recall@1 saturates on so small a world.
  for (const auto& r : *results) {
    for (const eval::Category c : eval::kAllCategories) {
      const char* category = eval::CategoryName(c);
      const auto* recall = r.evaluation.RecallN(c);
      const auto* pr = r.evaluation.Pr(c, 25.0);
      ASSERT_TRUE(recall != nullptr && pr != nullptr);
      EXPECT_NEAR(recall->recall[0], check.at("recall1").at(r.name).at(category).get<double>(),
                  5e-5) << r.name << " " << category;
      EXPECT_NEAR(pr->auc, check.at("auc25").at(r.name).at(category).get<double>(), 5e-5)
          << r.name << " " << category;
    }
  }
}

}  // namespace
}  // namespace radarplace
