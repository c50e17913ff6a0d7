#include "lib/eval/recipe.h"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "gtest/gtest.h"
#include "lib/eval/run_method.h"
#include "tests/common/scratch_dir.h"
#include "tests/eval/test_forays.h"

namespace radarplace::eval {
namespace {

const std::string kRecipes = std::string(RADARPLACE_SOURCE_DIR) + "/recipes";

TEST(Recipe, ParsesTheShippedRecipes) {
  auto ox = ReadRecipe(kRecipes + "/oxford.recipe");
  ASSERT_TRUE(ox.ok()) << ox.status();
  EXPECT_EQ(ox->map, "2019-01-18-14-46-59-radar-oxford-10k");
  EXPECT_EQ(ox->query, "2019-01-18-15-20-12-radar-oxford-10k");
  EXPECT_EQ(ox->eval.boundaries_m, (std::vector<double>{25, 50}));
  EXPECT_EQ(ox->eval.recall_at_n_boundary_m, 25);
  auto mr = ReadRecipe(kRecipes + "/mulran.recipe");
  ASSERT_TRUE(mr.ok()) << mr.status();
  EXPECT_EQ(mr->train_patterns, (std::vector<std::string>{"DCC*", "KAIST*", "Sejong*"}));
  EXPECT_EQ(mr->map.rfind("Riverside", 0), 0u);
}

TEST(Recipe, ErrorsNameTheLine) {
  auto bad = ParseRecipe("map = a\nquery = b\nboundaries_m = 25 fifty\n", "x.recipe");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("x.recipe:3"), std::string::npos) << bad.status();
  auto unknown = ParseRecipe("map = a\nquery = b\ncolour = red\n", "y.recipe");
  ASSERT_FALSE(unknown.ok());
  EXPECT_NE(unknown.status().message().find("y.recipe:3: unknown key 'colour'"), std::string::npos);
  EXPECT_FALSE(ParseRecipe("map = a\n", "z.recipe").ok());  // no query
  EXPECT_FALSE(ParseRecipe("just words\n", "w.recipe").ok());
}

TEST(Recipe, ResolvesMulRanSplitByPatterns) {
  const std::string root = radarplace::testing_util::ScratchPath("recipe_mulran_root");
  for (const char* d : {"DCC01", "DCC02", "KAIST03", "Sejong01", "Riverside01", "Riverside02", "Other"}) {
    std::filesystem::create_directories(root + "/" + d);
  }
  auto r = ReadRecipe(kRecipes + "/mulran.recipe");
  ASSERT_TRUE(r.ok());
  auto resolved = ResolveRecipe(*r, root, true);
  ASSERT_TRUE(resolved.ok()) << resolved.status();
  ASSERT_EQ(resolved->train_dirs.size(), 4u);
  EXPECT_EQ(std::filesystem::path(resolved->train_dirs[0]).filename(), "DCC01");
  EXPECT_EQ(std::filesystem::path(resolved->train_dirs[3]).filename(), "Sejong01");
  std::filesystem::remove_all(root + "/Riverside02");
  EXPECT_FALSE(ResolveRecipe(*r, root, true).ok());
}

// The Oxford recipe on hand-made forays laid out under the dataset's names, through the
// library and through the `radarplace eval` command line.
TEST(Recipe, OxfordRecipeRunsOnFoldersWithTheDatasetNames) {
  const std::string root = radarplace::testing_util::ScratchDir("recipe_oxford_root");
  std::filesystem::copy(testing::CachedMapAndQuery(), root, std::filesystem::copy_options::recursive);
  std::filesystem::rename(root + "/map", root + "/2019-01-18-14-46-59-radar-oxford-10k");
  std::filesystem::rename(root + "/query", root + "/2019-01-18-15-20-12-radar-oxford-10k");
  std::filesystem::create_directories(root + "/2019-01-10-11-46-21-radar-oxford-10k");
  std::filesystem::create_directories(root + "/not-a-foray");
  auto r = ReadRecipe(kRecipes + "/oxford.recipe");
  ASSERT_TRUE(r.ok());
  auto resolved = ResolveRecipe(*r, root, true);
  ASSERT_TRUE(resolved.ok()) << resolved.status();
  ASSERT_EQ(resolved->train_dirs.size(), 1u);
  EXPECT_EQ(std::filesystem::path(resolved->train_dirs[0]).filename(),
            "2019-01-10-11-46-21-radar-oxford-10k");

  auto map = radar::Foray::Open(resolved->map_dir);
  auto query = radar::Foray::Open(resolved->query_dir);
  ASSERT_TRUE(map.ok() && query.ok());
  baseline::ScanContextOptions sc;
  sc.num_candidates = r->sc_candidates;
  auto result = EvaluateScanContext(*map, *query, sc, r->eval, "SC", 2, false);
  ASSERT_TRUE(result.ok()) << result.status();
  EXPECT_EQ(result->evaluation.RecallN(Category::kAll)->num_queries, 30);

  const std::string cli = std::string(RADARPLACE_BINARY_DIR) + "/cli/radarplace";
  const std::string out = radarplace::testing_util::ScratchPath("recipe_oxford_eval");
  const std::string cmd = cli + " eval --recipe " + kRecipes + "/oxford.recipe --data-root " +
                          root + " --method scancontext --quiet --out " + out + " 2>&1";
  FILE* pipe = popen(cmd.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  std::string text;
  char buf[4096];
  while (size_t n = fread(buf, 1, sizeof buf, pipe)) text.append(buf, n);
  ASSERT_EQ(pclose(pipe), 0) << text;
  std::ifstream mj(out + "/metrics.json");
  const nlohmann::json j = nlohmann::json::parse(mj);
  EXPECT_EQ(j["method"], "scancontext");
  EXPECT_EQ(j["num_queries"], 30);
  // The command computes what the library computes.
  EXPECT_DOUBLE_EQ(j["recall_at_n"]["all"][0].get<double>(),
                   result->evaluation.RecallN(Category::kAll)->recall[0]);
  // A usage error exits 2 and names the problem.
  for (const auto& [args, named] : std::vector<std::pair<std::string, std::string>>{
           {"--headings 3", "--headings"},
           {"--sequence --normalize-variance-scale", "--normalize-variance-scale"},
           {"--sequence --combine-model m", "--combine-model"},
           {"--combine-weight 1.5", "--combine-weight"}}) {
    FILE* bad = popen((cli + " eval --method kl --map a --query b --out c " + args + " 2>&1").c_str(),
                      "r");
    ASSERT_NE(bad, nullptr);
    std::string bad_text;
    while (size_t n = fread(buf, 1, sizeof buf, bad)) bad_text.append(buf, n);
    EXPECT_EQ(WEXITSTATUS(pclose(bad)), 2) << args << ": " << bad_text;
    EXPECT_NE(bad_text.find(named), std::string::npos) << args << ": " << bad_text;
  }
  // A model combined with itself ranks as it does alone: each copy is divided by the
  // same scale, so the mix is the model's own distances, rescaled.
  const std::string model = std::string(RADARPLACE_SOURCE_DIR) + "/models/default";
  const std::string alone = radarplace::testing_util::ScratchPath("recipe_oxford_alone");
  const std::string mixed = radarplace::testing_util::ScratchPath("recipe_oxford_mixed");
  for (const auto& [dir, extra] :
       {std::pair{alone, std::string()},
        std::pair{mixed, " --combine-model " + model + " --combine-weight 0.3"}}) {
    FILE* run = popen((cli + " eval --recipe " + kRecipes + "/oxford.recipe --data-root " + root +
                       " --method cosine --model " + model + extra + " --quiet --out " + dir +
                       " 2>&1")
                          .c_str(),
                      "r");
    ASSERT_NE(run, nullptr);
    std::string run_text;
    while (size_t n = fread(buf, 1, sizeof buf, run)) run_text.append(buf, n);
    ASSERT_EQ(pclose(run), 0) << run_text;
  }
  std::ifstream alone_json(alone + "/metrics.json"), mixed_json(mixed + "/metrics.json");
  const nlohmann::json ja = nlohmann::json::parse(alone_json), jm = nlohmann::json::parse(mixed_json);
  EXPECT_EQ(ja["recall_at_n"], jm["recall_at_n"]);
  EXPECT_EQ(ja["recall_at_p"], jm["recall_at_p"]);
  std::ifstream mixed_report(mixed + "/report.md");
  const std::string mixed_text((std::istreambuf_iterator<char>(mixed_report)),
                               std::istreambuf_iterator<char>());
  EXPECT_NE(mixed_text.find("ranking combined with"), std::string::npos);
  // A missing foray is named.
  FILE* missing = popen((cli + " eval --method kl --map a --query b --out c 2>&1").c_str(), "r");
  ASSERT_NE(missing, nullptr);
  std::string missing_text;
  while (size_t n = fread(buf, 1, sizeof buf, missing)) missing_text.append(buf, n);
  EXPECT_NE(WEXITSTATUS(pclose(missing)), 0) << missing_text;
  EXPECT_NE(missing_text.find("a: no such foray directory"), std::string::npos) << missing_text;

  // SeqSLAM over any method's matrix, Scan Context's included; the method alone beside it.
  const std::string seq_out = radarplace::testing_util::ScratchPath("recipe_oxford_seqslam");
  FILE* ss = popen((cli + " eval --recipe " + kRecipes + "/oxford.recipe --data-root " + root +
                    " --method seqslam --base scancontext --seqslam-window 6 --quiet --out " +
                    seq_out + " 2>&1").c_str(), "r");
  ASSERT_NE(ss, nullptr);
  std::string ss_text;
  while (size_t n = fread(buf, 1, sizeof buf, ss)) ss_text.append(buf, n);
  ASSERT_EQ(pclose(ss), 0) << ss_text;
  std::ifstream sj(seq_out + "/metrics.json"), single_j(seq_out + "/single/metrics.json");
  ASSERT_TRUE(sj.good() && single_j.good()) << ss_text;
  EXPECT_EQ(nlohmann::json::parse(sj)["method"], "seqslam+scancontext");
  EXPECT_DOUBLE_EQ(nlohmann::json::parse(single_j)["recall_at_n"]["all"][0].get<double>(),
                   result->evaluation.RecallN(Category::kAll)->recall[0]);
  // The filter calibrates from embeddings: refused for Scan Context, naming the flag.
  FILE* no_seq = popen((cli + " eval --recipe " + kRecipes + "/oxford.recipe --data-root " + root +
                        " --method scancontext --sequence --out " + seq_out + "2 2>&1").c_str(), "r");
  ASSERT_NE(no_seq, nullptr);
  std::string no_seq_text;
  while (size_t n = fread(buf, 1, sizeof buf, no_seq)) no_seq_text.append(buf, n);
  EXPECT_EQ(WEXITSTATUS(pclose(no_seq)), 2) << no_seq_text;
  EXPECT_NE(no_seq_text.find("--sequence"), std::string::npos) << no_seq_text;
}

}  // namespace
}  // namespace radarplace::eval
