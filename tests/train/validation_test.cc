// Held-out validation during training: the logged score, the kept weights, the refusals.
#include "lib/train/validation.h"

#include <cmath>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "absl/strings/str_split.h"

#include "lib/eval/embed_foray.h"
#include "lib/model/embedder.h"
#include "lib/place/distances.h"
#include "lib/train/trainer.h"
#include "tests/common/scratch_dir.h"
#include "tests/eval/test_forays.h"
#include "tests/train/interrupted_run.h"
#include "tests/train/tiny_foray.h"

namespace radarplace::train {
namespace {

namespace fs = std::filesystem;

// Recall@1 at 25 m written out by hand from the definition: the nearest map scan by cosine
// distance of the deterministic embeddings is within 25 m; for rpt/rev only map scans of
// the other category's true pairs are hidden (|Δyaw| < 90° is rpt).
ValidationScore HandRecall(const std::string& model_dir, const std::string& root) {
  auto embedder = model::LoadEmbedder(model_dir, {.threads = 1});
  auto map = radar::Foray::Open(root + "/map");
  auto query = radar::Foray::Open(root + "/query");
  eval::EmbedForayOptions eo;
  eo.deterministic_only = true;
  eo.show_progress = false;
  auto me = eval::EmbedForay(*map, **embedder, eo);
  auto qe = eval::EmbedForay(*query, **embedder, eo);
  const int d = me->dim;
  double score[3] = {0, 0, 0};
  for (int category = 0; category < 3; ++category) {  // all, rpt, rev
    int counted = 0, correct = 0;
    for (int64_t q = 0; q < qe->rows; ++q) {
      const auto& qp = query->poses()[q];
      float best = INFINITY;
      bool best_true = false, any_true = false;
      for (int64_t m = 0; m < me->rows; ++m) {
        const auto& mp = map->poses()[m];
        const bool near = std::hypot(qp.x - mp.x, qp.y - mp.y) <= 25.0;
        const double dyaw = std::abs(std::remainder(qp.yaw - mp.yaw, 2 * M_PI));
        const bool rpt = dyaw < M_PI / 2;
        if (near && ((category == 1 && !rpt) || (category == 2 && rpt))) continue;  // masked
        any_true |= near;
        const float dist = place::CosineDistance(&qe->deterministic[q * d], &me->deterministic[m * d], d);
        if (dist < best) {
          best = dist;
          best_true = near;
        }
      }
      if (!any_true) continue;
      ++counted;
      correct += best_true;
    }
    score[category] = counted ? static_cast<double>(correct) / counted : 0;
  }
  return {score[0], score[1], score[2]};
}

TrainOptions ValidatedRun(const std::string& out, const std::string& root) {
  static const std::string foray = [] {
    const std::string d = radarplace::testing_util::ScratchPath("val_train_foray");
    testing_util::WriteTinyForay(d, testing_util::EvenTimes(48));
    return d;
  }();
  TrainOptions o;
  o.train_forays = {foray};
  o.out_dir = out;
  o.width = 32;
  o.dim = 16;
  o.epochs = 2;
  o.steps_per_epoch = 3;
  o.batch = 4;
  o.threads = 1;
  o.seed = 3;
  o.show_progress = false;
  o.val_maps = {root + "/map"};
  o.val_queries = {root + "/query"};
  o.validate_every = 2;
  return o;
}

TEST(ValidationTest, ScoresExactlyWhatTheDefinitionGivesAndKeepsTheBestWeights) {
  const std::string& root = eval::testing::CachedMapAndQuery();
  const std::string out = radarplace::testing_util::ScratchPath("validated");
  auto result = Train(ValidatedRun(out, root));
  ASSERT_TRUE(result.ok()) << result.status();
  EXPECT_EQ(result->validations, 3);  // steps 2, 4, 6 (the last)
  ASSERT_GE(result->best_step, 0);

  // The log has one score per validation, and its best is what the model folder holds.
  std::ifstream csv(out + "/train_log.csv");
  std::string line;
  std::getline(csv, line);
  EXPECT_EQ(line, "epoch,step,loss,images_per_s,val_recall1_all,val_recall1_rpt,val_recall1_rev");
  int validated = 0;
  double best = -1;
  while (std::getline(csv, line)) {
    const std::vector<std::string> fields = absl::StrSplit(line, ',');
    ASSERT_EQ(fields.size(), 7u) << line;
    if (fields[4].empty()) continue;  // not validated at this step
    ++validated;
    best = std::max(best, std::stod(fields[4]));
  }
  EXPECT_EQ(validated, 3);
  EXPECT_NEAR(best, result->kept_score.recall1_all, 1e-6);  // the log keeps 6 decimals

  auto validator = Validator::Open(root + "/map", root + "/query", {});
  ASSERT_TRUE(validator.ok()) << validator.status();
  auto score = validator->Score(out, 1);
  ASSERT_TRUE(score.ok()) << score.status();
  EXPECT_DOUBLE_EQ(score->recall1_all, result->kept_score.recall1_all);
  EXPECT_DOUBLE_EQ(score->recall1_rpt, result->kept_score.recall1_rpt);
  EXPECT_DOUBLE_EQ(score->recall1_rev, result->kept_score.recall1_rev);
  const ValidationScore hand = HandRecall(out, root);
  EXPECT_DOUBLE_EQ(score->recall1_all, hand.recall1_all);
  EXPECT_DOUBLE_EQ(score->recall1_rpt, hand.recall1_rpt);
  EXPECT_DOUBLE_EQ(score->recall1_rev, hand.recall1_rev);
  EXPECT_TRUE(fs::exists(out + "/best_weights.pt"));

  // The initial weights were scored before the first step and recorded beside the best.
  ASSERT_TRUE(result->initial.has_value());
  EXPECT_GT(result->initial->recall1_all, 0);
  EXPECT_LE(result->initial->recall1_all, 1);
  std::ifstream manifest_file(out + "/model.json");
  const auto manifest = nlohmann::json::parse(manifest_file);
  const auto& initial = manifest.at("training").at("validation").at("initial");
  EXPECT_DOUBLE_EQ(initial.at("recall1_all").get<double>(), result->initial->recall1_all);
  EXPECT_DOUBLE_EQ(initial.at("recall1_rev").get<double>(), result->initial->recall1_rev);
}

// A run of 0 epochs writes its initial weights untrained and scores them: the folder is
// the baseline, so its recorded score is exactly what validating the folder gives, by
// the definition.
TEST(ValidationTest, ZeroEpochsScoresAndRecordsTheInitialWeights) {
  const std::string& root = eval::testing::CachedMapAndQuery();
  const std::string out = radarplace::testing_util::ScratchPath("zero_epochs");
  auto o = ValidatedRun(out, root);
  o.epochs = 0;
  auto result = Train(o);
  ASSERT_TRUE(result.ok()) << result.status();
  EXPECT_EQ(result->steps_done, 0);
  EXPECT_EQ(result->validations, 0);
  EXPECT_EQ(result->best_step, -1);
  const ValidationScore hand = HandRecall(out, root);
  ASSERT_TRUE(result->initial.has_value());
  EXPECT_DOUBLE_EQ(result->initial->recall1_all, hand.recall1_all);
  EXPECT_DOUBLE_EQ(result->initial->recall1_rpt, hand.recall1_rpt);
  EXPECT_DOUBLE_EQ(result->initial->recall1_rev, hand.recall1_rev);
  std::ifstream in(out + "/model.json");
  const auto manifest = nlohmann::json::parse(in);
  const auto& validation = manifest.at("training").at("validation");
  EXPECT_DOUBLE_EQ(validation.at("initial").at("recall1_all").get<double>(), hand.recall1_all);
  EXPECT_FALSE(validation.contains("best_step"));
  EXPECT_FALSE(validation.contains("recall1_all"));  // no trained step to report
  EXPECT_EQ(validation.at("map").get<std::string>(), root + "/map");
  EXPECT_FALSE(fs::exists(out + "/best_weights.pt"));
}

// The starting weights as a candidate. A step of 1e-9 leaves every validated score
// where the starting weights' is (a tie, which the earlier weights win) while it still
// moves the small weights, so the kept folder tells the two apart by its model id.
TEST(ValidationTest, StartingWeightsAreKeptWhenNoStepBeatsThem) {
  const std::string& root = eval::testing::CachedMapAndQuery();
  auto untrained = ValidatedRun(radarplace::testing_util::ScratchPath("candidate_initial"), root);
  untrained.epochs = 0;
  auto initial = Train(untrained);
  ASSERT_TRUE(initial.ok()) << initial.status();

  auto o = ValidatedRun(radarplace::testing_util::ScratchPath("candidate_kept"), root);
  o.learning_rate = 1e-9;
  o.initial_candidate = true;
  auto kept = Train(o);
  ASSERT_TRUE(kept.ok()) << kept.status();
  EXPECT_TRUE(kept->kept_initial);
  EXPECT_EQ(kept->best_step, -1);
  EXPECT_EQ(kept->validations, 3);
  EXPECT_EQ(kept->model_id, initial->model_id);  // the starting weights, bit for bit
  ASSERT_TRUE(kept->initial.has_value());
  EXPECT_DOUBLE_EQ(kept->kept_score.recall1_all, kept->initial->recall1_all);
  std::ifstream in(o.out_dir + "/model.json");
  const auto manifest = nlohmann::json::parse(in);
  const auto& training = manifest.at("training");
  EXPECT_TRUE(training.at("initial_candidate").get<bool>());
  const auto& validation = training.at("validation");
  EXPECT_EQ(validation.at("kept").get<std::string>(), "initial");
  EXPECT_FALSE(validation.contains("best_step"));
  EXPECT_DOUBLE_EQ(validation.at("recall1_all").get<double>(), kept->initial->recall1_all);
  EXPECT_DOUBLE_EQ(HandRecall(o.out_dir, root).recall1_all, kept->initial->recall1_all);

  // The same run without the candidate keeps its first validated step: other weights.
  auto plain = ValidatedRun(radarplace::testing_util::ScratchPath("candidate_off"), root);
  plain.learning_rate = 1e-9;
  auto stepped = Train(plain);
  ASSERT_TRUE(stepped.ok()) << stepped.status();
  EXPECT_FALSE(stepped->kept_initial);
  EXPECT_EQ(stepped->best_step, 1);  // the first validation (after step 2); ties keep it
  EXPECT_NE(stepped->model_id, initial->model_id);
  EXPECT_DOUBLE_EQ(stepped->kept_score.recall1_all, kept->kept_score.recall1_all);
  std::ifstream plain_in(plain.out_dir + "/model.json");
  const auto plain_manifest = nlohmann::json::parse(plain_in);
  EXPECT_FALSE(plain_manifest.at("training").contains("initial_candidate"));
  EXPECT_FALSE(plain_manifest.at("training").at("validation").contains("kept"));

  // Interrupted after its first epoch and resumed, the run still ends on the starting
  // weights: the checkpoint carries them.
  auto interrupted = ValidatedRun(radarplace::testing_util::ScratchPath("candidate_resumed"), root);
  interrupted.learning_rate = 1e-9;
  interrupted.initial_candidate = true;
  auto resumed = testing_util::TrainInterruptedAfterFirstEpoch(interrupted);
  ASSERT_TRUE(resumed.ok()) << resumed.status();
  EXPECT_TRUE(resumed->kept_initial);
  EXPECT_EQ(resumed->model_id, initial->model_id);
}

// A step that scores above the starting weights is kept as before, candidate or not.
TEST(ValidationTest, AStepThatBeatsTheStartingWeightsIsKept) {
  const std::string& root = eval::testing::CachedMapAndQuery();
  auto plain = Train(ValidatedRun(radarplace::testing_util::ScratchPath("beat_plain"), root));
  ASSERT_TRUE(plain.ok()) << plain.status();
  ASSERT_TRUE(plain->initial.has_value());
  auto o = ValidatedRun(radarplace::testing_util::ScratchPath("beat_candidate"), root);
  o.initial_candidate = true;
  auto candidate = Train(o);
  ASSERT_TRUE(candidate.ok()) << candidate.status();
  // This run's training helps: its best step scores above the starting weights.
  ASSERT_GT(plain->kept_score.recall1_all, plain->initial->recall1_all);
  EXPECT_FALSE(candidate->kept_initial);
  EXPECT_EQ(candidate->best_step, plain->best_step);
  EXPECT_DOUBLE_EQ(candidate->kept_score.recall1_all, plain->kept_score.recall1_all);
  EXPECT_EQ(candidate->model_id, plain->model_id);
}

TEST(ValidationTest, ResumedRunKeepsTheSameBestWeights) {
  const std::string& root = eval::testing::CachedMapAndQuery();
  // Validated at epoch ends only, so the shorter first run validates where the
  // uninterrupted one does.
  auto options = [&](const std::string& out) {
    auto o = ValidatedRun(out, root);
    o.validate_every = 0;
    return o;
  };
  auto straight = Train(options(radarplace::testing_util::ScratchPath("straight")));
  ASSERT_TRUE(straight.ok()) << straight.status();
  const std::string out = radarplace::testing_util::ScratchPath("resumed");
  auto resumed = testing_util::TrainInterruptedAfterFirstEpoch(options(out));
  ASSERT_TRUE(resumed.ok()) << resumed.status();
  EXPECT_EQ(resumed->best_step, straight->best_step);
  EXPECT_DOUBLE_EQ(resumed->kept_score.recall1_all, straight->kept_score.recall1_all);
  EXPECT_EQ(resumed->model_id, straight->model_id);
  // The initial weights' score survives the interruption: the checkpoint carries it into
  // the resumed run's result and model.json.
  ASSERT_TRUE(resumed->initial.has_value() && straight->initial.has_value());
  EXPECT_DOUBLE_EQ(resumed->initial->recall1_all, straight->initial->recall1_all);
  EXPECT_DOUBLE_EQ(resumed->initial->recall1_rev, straight->initial->recall1_rev);
  std::ifstream in(out + "/model.json");
  const auto manifest = nlohmann::json::parse(in);
  EXPECT_DOUBLE_EQ(
      manifest.at("training").at("validation").at("initial").at("recall1_all").get<double>(),
      straight->initial->recall1_all);
}

TEST(ValidationTest, RefusesTrainingForaysAndHalfPairs) {
  const std::string& root = eval::testing::CachedMapAndQuery();
  auto same = Validator::Open(root + "/map", root + "/query", {root + "/map/"});
  ASSERT_FALSE(same.ok());
  EXPECT_NE(same.status().message().find("also a training foray"), std::string::npos);
  auto o = ValidatedRun(radarplace::testing_util::ScratchPath("half"), root);
  o.val_queries.clear();
  const auto half = ValidateTrainOptions(o);
  EXPECT_NE(half.message().find("both a map and a query"), std::string::npos) << half;
  o = ValidatedRun(radarplace::testing_util::ScratchPath("no_gt"), root);
  o.val_maps = {o.train_forays[0] + "_missing"};
  EXPECT_FALSE(ValidateTrainOptions(o).ok());
  auto unpaired = Validator::Open({root + "/map", root + "/query"}, {root + "/query"}, {});
  EXPECT_NE(unpaired.status().message().find("in pairs, got 2 map and 1 query"), std::string::npos)
      << unpaired.status();
}

// Two pairs pool their queries: each category's Recall@1 over both pairs is the sum of
// the pairs' correct queries over the sum of their queries. The second pair is the first
// driven the other way round (the query foray as map), another query set.
TEST(ValidationTest, SeveralPairsPoolTheirQueries) {
  const std::string& root = eval::testing::CachedMapAndQuery();
  const std::string out = radarplace::testing_util::ScratchPath("pooled_model");
  auto o = ValidatedRun(out, root);
  o.epochs = 1;
  o.steps_per_epoch = 1;
  o.val_maps.clear();
  o.val_queries.clear();
  ASSERT_TRUE(Train(o).ok());
  auto forward = Validator::Open(root + "/map", root + "/query", {});
  auto backward = Validator::Open(root + "/query", root + "/map", {});
  auto both = Validator::Open({root + "/map", root + "/query"}, {root + "/query", root + "/map"}, {});
  ASSERT_TRUE(forward.ok() && backward.ok() && both.ok()) << both.status();
  EXPECT_EQ(both->pairs(), 2u);
  auto a = forward->Score(out, 1), b = backward->Score(out, 1), ab = both->Score(out, 1);
  ASSERT_TRUE(a.ok() && b.ok() && ab.ok());
  ASSERT_GT(a->queries_all, 0);
  ASSERT_GT(b->queries_all, 0);
  EXPECT_EQ(ab->queries_all, a->queries_all + b->queries_all);
  EXPECT_EQ(ab->queries_rev, a->queries_rev + b->queries_rev);
  const double correct_a = std::round(a->recall1_all * a->queries_all);
  const double correct_b = std::round(b->recall1_all * b->queries_all);
  EXPECT_NEAR(ab->recall1_all, (correct_a + correct_b) / (a->queries_all + b->queries_all), 1e-12);
  const double rpt = (std::round(a->recall1_rpt * a->queries_rpt) +
                      std::round(b->recall1_rpt * b->queries_rpt)) /
                     (a->queries_rpt + b->queries_rpt);
  EXPECT_NEAR(ab->recall1_rpt, rpt, 1e-12);
  // By hand, a pooled rev with no rev queries anywhere is 0, not a division by zero.
  ValidationScore none_rev{0.5, 0.5, 0, 4, 4, 0};
  EXPECT_EQ(PoolScores({none_rev, none_rev}).recall1_rev, 0);
  EXPECT_DOUBLE_EQ(PoolScores({{1.0, 1.0, 0, 2, 2, 0}, {0.25, 0.25, 0, 4, 4, 0}}).recall1_all, 0.5);
}

}  // namespace
}  // namespace radarplace::train
