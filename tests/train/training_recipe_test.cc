// The training recipes: the shipped one is the recipe the shipped model was trained
// with, the paper's has none of the additions, and the command-line options of
// `radarplace train` / `ablation` start from a recipe and override it.
#include "lib/train/training_recipe.h"

#include <fstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli/recipe_options.h"

namespace radarplace::train {
namespace {

using ::testing::HasSubstr;

// models/default/FOLDER/model.json; "" for the shipped composite itself.
nlohmann::json ShippedManifest(const std::string& folder = "") {
  std::ifstream in(std::string(RADARPLACE_SOURCE_DIR) + "/models/default/" +
                   (folder.empty() ? "" : folder + "/") + "model.json");
  EXPECT_TRUE(in.good()) << folder;
  return nlohmann::json::parse(in);
}

// The training record of one network trained with the shipped recipe.
void ExpectShippedRecipe(const nlohmann::json& model) {
  const nlohmann::json& t = model.at("training");
  TrainOptions o;
  ApplyTrainingRecipe(TrainingRecipe::kShipped, &o);
  EXPECT_EQ(o.strategy, t.at("strategy").get<std::string>());
  EXPECT_EQ(o.head, t.at("head").get<std::string>());
  EXPECT_DOUBLE_EQ(o.offset_m, t.at("offset_m").get<double>());
  EXPECT_EQ(o.one_foray_per_batch, t.at("one_foray_per_batch").get<bool>());
  EXPECT_DOUBLE_EQ(o.cross_drive_radius_m, t.at("cross_drive").at("radius_m").get<double>());
  EXPECT_DOUBLE_EQ(o.cross_drive_share, t.at("cross_drive").at("share").get<double>());
  EXPECT_TRUE(o.cross_drive_optional);
  EXPECT_DOUBLE_EQ(o.augment.gain_db, t.at("augment").at("gain_db").get<double>());
  EXPECT_DOUBLE_EQ(o.augment.contrast, t.at("augment").at("contrast").get<double>());
  EXPECT_EQ(o.augment.occluders, t.at("augment").at("occluders").get<int>());
  EXPECT_DOUBLE_EQ(o.augment.occluder_min_m, t.at("augment").at("occluder_m")[0].get<double>());
  EXPECT_DOUBLE_EQ(o.augment.occluder_max_m, t.at("augment").at("occluder_m")[1].get<double>());
  EXPECT_EQ(o.query_headings, model.at("query_headings").get<int>());
  EXPECT_DOUBLE_EQ(o.query_lateral_m, model.at("query_lateral_m").get<double>());
  // What the recipe leaves to TrainOptions' defaults matches too.
  EXPECT_EQ(o.batch, t.at("batch").get<int>());
  EXPECT_DOUBLE_EQ(o.learning_rate, t.at("learning_rate").get<double>());
  EXPECT_DOUBLE_EQ(o.temperature, t.at("temperature").get<double>());
  EXPECT_DOUBLE_EQ(o.d_min_s, t.at("d_min_s").get<double>());
  EXPECT_DOUBLE_EQ(o.d_max_s, t.at("d_max_s").get<double>());
  EXPECT_EQ(o.preset, model.at("backbone").get<std::string>());
}

// Both networks of the shipped composite were trained with the shipped recipe, the
// second at 2 m per pixel; the composite searches queries as the recipe validates.
TEST(TrainingRecipeTest, ShippedRecipeIsWhatTheShippedModelWasTrainedWith) {
  const nlohmann::json composite = ShippedManifest();
  ASSERT_EQ(composite.at("members"), nlohmann::json({"member-1", "member-2"}));
  TrainOptions o;
  ApplyTrainingRecipe(TrainingRecipe::kShipped, &o);
  EXPECT_EQ(o.query_headings, composite.at("query_headings").get<int>());
  EXPECT_DOUBLE_EQ(o.query_lateral_m, composite.at("query_lateral_m").get<double>());
  for (const auto& [folder, metres_per_pixel] : {std::pair{"member-1", 1.0}, {"member-2", 2.0}}) {
    SCOPED_TRACE(folder);
    const nlohmann::json model = ShippedManifest(folder);
    EXPECT_DOUBLE_EQ(model.at("metres_per_pixel").get<double>(), metres_per_pixel);
    ExpectShippedRecipe(model);
  }
}

TEST(TrainingRecipeTest, PaperRecipeHasNoneOfTheAdditions) {
  TrainOptions o;
  ApplyTrainingRecipe(TrainingRecipe::kShipped, &o);
  ApplyTrainingRecipe(TrainingRecipe::kPaper, &o);  // undoes every addition
  EXPECT_EQ(o.strategy, "vTR2");
  EXPECT_EQ(o.head, "");
  EXPECT_EQ(o.offset_m, 0);
  EXPECT_FALSE(o.one_foray_per_batch);
  EXPECT_EQ(o.cross_drive_radius_m, 0);
  EXPECT_FALSE(o.augment.enabled());
  EXPECT_EQ(o.query_headings, 1);
  EXPECT_EQ(o.query_lateral_m, 0);
}

TEST(TrainingRecipeTest, PaperPresetDefaultsToThePapersRecipe) {
  EXPECT_EQ(DefaultTrainingRecipe("paper"), TrainingRecipe::kPaper);
  EXPECT_EQ(DefaultTrainingRecipe("lite"), TrainingRecipe::kShipped);
  EXPECT_EQ(DefaultTrainingRecipe("ring"), TrainingRecipe::kShipped);
  EXPECT_EQ(*ParseTrainingRecipe("paper"), TrainingRecipe::kPaper);
  EXPECT_EQ(*ParseTrainingRecipe("shipped"), TrainingRecipe::kShipped);
  auto bad = ParseTrainingRecipe("fleet");
  ASSERT_FALSE(bad.ok());
  EXPECT_THAT(bad.status().message(), HasSubstr("'fleet'"));
}

// Parses `args` with the recipe options the way `radarplace train` declares them.
absl::Status Read(const std::vector<std::string>& args, const std::string& preset,
                  TrainOptions* o, TrainingRecipe* recipe) {
  ArgParser parser("radarplace train", "test");
  cli::AddRecipeOptions(parser, /*with_strategy=*/true);
  if (absl::Status s = parser.Parse(args); !s.ok()) return s;
  o->preset = preset;
  return cli::ReadRecipeOptions(parser, "radarplace train", true, o, recipe);
}

TEST(RecipeOptionsTest, NoOptionsGiveThePresetsRecipe) {
  TrainOptions o;
  TrainingRecipe recipe;
  ASSERT_TRUE(Read({}, "lite", &o, &recipe).ok());
  EXPECT_EQ(recipe, TrainingRecipe::kShipped);
  EXPECT_EQ(o.strategy, "vT");
  EXPECT_EQ(o.query_headings, 2);
  EXPECT_TRUE(o.augment.enabled());
  TrainOptions ring;
  ASSERT_TRUE(Read({}, "ring", &ring, &recipe).ok());
  EXPECT_EQ(ring.query_headings, 1);  // the ring trunk is heading-invariant
  EXPECT_EQ(ring.query_lateral_m, 3.5);
  TrainOptions p;
  ASSERT_TRUE(Read({}, "paper", &p, &recipe).ok());
  EXPECT_EQ(recipe, TrainingRecipe::kPaper);
  EXPECT_EQ(p.strategy, "vTR2");
  EXPECT_FALSE(p.augment.enabled());
}

TEST(RecipeOptionsTest, OptionsGivenOverrideTheRecipe) {
  TrainOptions o;
  TrainingRecipe recipe;
  ASSERT_TRUE(Read({"--defaults", "paper", "--offset", "2", "--augment", "--strategy", "vT",
                    "--query-lateral", "2.5", "--query-headings", "4"},
                   "lite", &o, &recipe)
                  .ok());
  EXPECT_EQ(recipe, TrainingRecipe::kPaper);
  EXPECT_EQ(o.strategy, "vT");
  EXPECT_EQ(o.offset_m, 2);
  EXPECT_TRUE(o.augment.enabled());
  EXPECT_FALSE(o.one_foray_per_batch);
  EXPECT_EQ(o.query_headings, 4);
  EXPECT_EQ(o.query_lateral_m, 2.5);

  TrainOptions s;
  ASSERT_TRUE(Read({"--no-augment", "--no-one-foray-batches", "--cross-drive-radius", "8"}, "lite",
                   &s, &recipe)
                  .ok());
  EXPECT_FALSE(s.augment.enabled());
  EXPECT_FALSE(s.one_foray_per_batch);
  EXPECT_EQ(s.cross_drive_radius_m, 8);
  // A radius given on the command line is meant: forays without poses are an error then.
  EXPECT_FALSE(s.cross_drive_optional);
}

TEST(RecipeOptionsTest, BadValuesNameTheOption) {
  TrainOptions o;
  TrainingRecipe recipe;
  absl::Status s = Read({"--defaults", "fleet"}, "lite", &o, &recipe);
  EXPECT_THAT(s.message(), HasSubstr("--defaults"));
  EXPECT_THAT(s.message(), HasSubstr("'fleet'"));
  s = Read({"--augment", "--no-augment"}, "lite", &o, &recipe);
  EXPECT_THAT(s.message(), HasSubstr("--augment and --no-augment"));
  s = Read({"--offset", "wide"}, "lite", &o, &recipe);
  EXPECT_THAT(s.message(), HasSubstr("--offset"));
  s = Read({"--query-headings", "two"}, "lite", &o, &recipe);
  EXPECT_THAT(s.message(), HasSubstr("--query-headings"));
}

}  // namespace
}  // namespace radarplace::train
