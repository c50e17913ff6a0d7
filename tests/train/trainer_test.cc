// The trainer through its torch-free API, on tiny hand-made forays.
#include "lib/train/trainer.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "lib/model/embedder.h"
#include "tests/common/scratch_dir.h"
#include "tests/train/interrupted_run.h"
#include "tests/train/tiny_foray.h"

namespace radarplace::train {
namespace {

namespace fs = std::filesystem;
using testing_util::EvenTimes;
using testing_util::WriteTinyForay;

// Nothing at the returned path yet: the trainer makes its own output folder.
std::string Fresh(const std::string& name) { return radarplace::testing_util::ScratchPath(name); }

const std::string& TinyForay() {
  static const std::string dir = [] {
    const std::string d = Fresh("foray");
    WriteTinyForay(d, EvenTimes(48));  // 12 s at 4 Hz
    return d;
  }();
  return dir;
}

TrainOptions Tiny(const std::string& out, const std::string& strategy = "vTR2") {
  TrainOptions o;
  o.train_forays = {TinyForay()};
  o.out_dir = out;
  o.strategy = strategy;
  o.width = 32;
  o.dim = 16;
  o.epochs = 2;
  o.steps_per_epoch = 3;
  o.batch = 4;
  o.threads = 1;
  o.loader_threads = 2;
  o.seed = 5;
  o.show_progress = false;
  return o;
}

TEST(TrainerTest, WritesModelFolderLogCurveAndCheckpoint) {
  const std::string out = Fresh("run");
  int calls = 0;
  auto o = Tiny(out);
  o.on_step = [&](int, int64_t, double loss) {
    ++calls;
    EXPECT_GT(loss, 0.0);
  };
  auto result = Train(o);
  ASSERT_TRUE(result.ok()) << result.status();
  EXPECT_EQ(calls, 6);
  EXPECT_EQ(result->steps_done, 6);
  EXPECT_EQ(result->epochs_done, 2);
  EXPECT_EQ(result->epoch_losses.size(), 2u);
  EXPECT_GT(result->scans_per_second, 0);
  for (const char* f : {"model.json", "weights.pt", "train_log.csv", "loss_curve.png",
                        "checkpoint/state.json", "checkpoint/optimizer.pt"}) {
    EXPECT_TRUE(fs::exists(out + "/" + f)) << f;
  }
  std::ifstream csv(out + "/train_log.csv");
  std::string line;
  int lines = 0;
  while (std::getline(csv, line)) ++lines;
  EXPECT_EQ(lines, 7);  // header + 6 steps
  auto embedder = model::LoadEmbedder(out, {.threads = 1});
  ASSERT_TRUE(embedder.ok()) << embedder.status();
  EXPECT_EQ((*embedder)->info().model_id, result->model_id);
  EXPECT_EQ((*embedder)->info().strategy, "vTR2");
  EXPECT_EQ((*embedder)->info().width, 32);
}

// Validation scores with query_lateral_m; the finished model.json records the served
// search when one is given, and a search the image cannot render is refused up front.
TEST(TrainerTest, ModelJsonRecordsTheServedLateralSearch) {
  const std::string out = Fresh("served_lateral");
  auto o = Tiny(out);
  o.query_lateral_m = 0;
  o.served_lateral_m = 3;
  auto result = Train(o);
  ASSERT_TRUE(result.ok()) << result.status();
  auto embedder = model::LoadEmbedder(out, {.threads = 1});
  ASSERT_TRUE(embedder.ok()) << embedder.status();
  EXPECT_DOUBLE_EQ((*embedder)->info().query_lateral_m, 3);

  auto unset = Tiny(Fresh("served_lateral_unset"));
  unset.query_lateral_m = 2;
  auto plain = Train(unset);
  ASSERT_TRUE(plain.ok()) << plain.status();
  auto plain_embedder = model::LoadEmbedder(unset.out_dir, {.threads = 1});
  ASSERT_TRUE(plain_embedder.ok()) << plain_embedder.status();
  EXPECT_DOUBLE_EQ((*plain_embedder)->info().query_lateral_m, 2);

  auto too_far = Tiny(Fresh("served_lateral_bad"));
  too_far.served_lateral_m = 20;  // 20 pixels of 1 m; a 32-pixel image allows 15
  EXPECT_THAT(std::string(ValidateTrainOptions(too_far).message()),
              testing::AllOf(testing::HasSubstr("served-lateral"),
                             testing::HasSubstr("expected 0 or 1..15 pixels"),
                             testing::HasSubstr("got 20 m")));
  EXPECT_FALSE(fs::exists(too_far.out_dir));
}

TEST(TrainerTest, SeededRunsAreReproducibleAndResumeMatchesOneRun) {
  auto straight = Train(Tiny(Fresh("a")));
  auto again = Train(Tiny(Fresh("b")));
  ASSERT_TRUE(straight.ok() && again.ok());
  EXPECT_EQ(straight->model_id, again->model_id);
  EXPECT_EQ(straight->epoch_losses, again->epoch_losses);

  auto resumed = testing_util::TrainInterruptedAfterFirstEpoch(Tiny(Fresh("resumed")));
  ASSERT_TRUE(resumed.ok()) << resumed.status();
  EXPECT_EQ(resumed->steps_done, 6);
  EXPECT_EQ(resumed->model_id, straight->model_id);

  auto other_seed = Tiny(Fresh("c"));
  other_seed.seed = 6;
  auto different = Train(other_seed);
  ASSERT_TRUE(different.ok());
  EXPECT_NE(different->model_id, straight->model_id);
}

// Averaging changes which weights are kept but not how training goes (the same losses),
// is recorded in model.json, and resumes exactly: the average is checkpointed.
TEST(TrainerTest, WeightAverageIsKeptRecordedAndResumedExactly) {
  const std::string plain_out = Fresh("wa_plain");
  auto plain = Train(Tiny(plain_out));
  auto averaged_options = Tiny(Fresh("wa_straight"));
  averaged_options.weight_average_decay = 0.5;
  auto averaged = Train(averaged_options);
  ASSERT_TRUE(plain.ok() && averaged.ok()) << averaged.status();
  EXPECT_EQ(averaged->epoch_losses, plain->epoch_losses);
  EXPECT_NE(averaged->model_id, plain->model_id);
  std::ifstream manifest(averaged_options.out_dir + "/model.json");
  std::stringstream text;
  text << manifest.rdbuf();
  EXPECT_THAT(text.str(), testing::ContainsRegex("\"weight_average_decay\": ?0\\.5"));
  EXPECT_TRUE(fs::exists(averaged_options.out_dir + "/checkpoint/weight_average.pt"));

  auto interrupted = Tiny(Fresh("wa_resumed"));
  interrupted.weight_average_decay = 0.5;
  auto resumed = testing_util::TrainInterruptedAfterFirstEpoch(interrupted);
  ASSERT_TRUE(resumed.ok()) << resumed.status();
  EXPECT_EQ(resumed->model_id, averaged->model_id);

  // A checkpoint made without averaging does not resume into a run that averages.
  auto switched = Tiny(plain_out);
  switched.weight_average_decay = 0.5;
  switched.resume = true;
  EXPECT_EQ(Train(switched).status().code(), absl::StatusCode::kFailedPrecondition);

  for (double decay : {-0.1, 1.0}) {
    auto bad = Tiny(Fresh("wa_bad"));
    bad.weight_average_decay = decay;
    EXPECT_THAT(std::string(ValidateTrainOptions(bad).message()),
                testing::HasSubstr("weight-average: expected a decay in [0, 1)"));
  }
}

TEST(TrainerTest, FamilyLossTrainsIsRecordedAndNeedsTheProjectionHead) {
  auto plain_options = Tiny(Fresh("family_plain"));
  plain_options.head = "projection";
  auto family_options = plain_options;
  family_options.out_dir = Fresh("family_loss");
  family_options.family_loss_weight = 1.0;
  auto plain = Train(plain_options);
  auto family = Train(family_options);
  ASSERT_TRUE(plain.ok() && family.ok()) << family.status();
  // Same batches and masks; the added term changes the loss and so the weights.
  ASSERT_EQ(family->epoch_losses.size(), plain->epoch_losses.size());
  EXPECT_NE(family->epoch_losses, plain->epoch_losses);
  EXPECT_NE(family->model_id, plain->model_id);
  for (double loss : family->epoch_losses) EXPECT_TRUE(std::isfinite(loss));
  std::ifstream manifest(family_options.out_dir + "/model.json");
  std::stringstream text;
  text << manifest.rdbuf();
  EXPECT_THAT(text.str(), testing::ContainsRegex("\"family_loss_weight\": ?1"));
  EXPECT_THAT(text.str(), testing::Not(testing::HasSubstr("family_loss_variances_only")));

  // The variances-only term is another gradient (none through the means), so other
  // weights; it is recorded.
  auto variances_options = family_options;
  variances_options.out_dir = Fresh("family_variances_only");
  variances_options.family_loss_variances_only = true;
  auto variances = Train(variances_options);
  ASSERT_TRUE(variances.ok()) << variances.status();
  EXPECT_NE(variances->model_id, family->model_id);
  EXPECT_NE(variances->model_id, plain->model_id);
  std::ifstream variances_manifest(variances_options.out_dir + "/model.json");
  std::stringstream variances_text;
  variances_text << variances_manifest.rdbuf();
  EXPECT_THAT(variances_text.str(),
              testing::ContainsRegex("\"family_loss_variances_only\": ?true"));
  auto without_loss = Tiny(Fresh("family_variances_without_loss"));
  without_loss.head = "projection";
  without_loss.family_loss_variances_only = true;
  EXPECT_THAT(std::string(ValidateTrainOptions(without_loss).message()),
              testing::HasSubstr("family-loss-variances-only: needs a family loss"));

  auto classifier = Tiny(Fresh("family_classifier"));
  classifier.head = "classifier";
  classifier.family_loss_weight = 1.0;
  EXPECT_THAT(std::string(ValidateTrainOptions(classifier).message()),
              testing::HasSubstr("family-loss: the families' closed form needs the projection "
                                 "head, got head classifier"));
  auto negative = Tiny(Fresh("family_negative"));
  negative.head = "projection";
  negative.family_loss_weight = -1;
  EXPECT_THAT(std::string(ValidateTrainOptions(negative).message()),
              testing::HasSubstr("family-loss: expected a weight >= 0"));
}

// By default the cache holds every training scan, so each is decoded once; with 0 every
// read decodes. Either way the model is the same.
TEST(TrainerTest, ScanCacheHoldsEveryScanByDefaultAndCanBeTurnedOff) {
  auto cached = Tiny(Fresh("cache_auto"));
  cached.epochs = 1;
  cached.steps_per_epoch = 20;
  ASSERT_EQ(cached.cache_mb, -1);
  auto uncached = cached;
  uncached.out_dir = Fresh("cache_off");
  uncached.cache_mb = 0;
  auto a = Train(cached);
  auto b = Train(uncached);
  ASSERT_TRUE(a.ok()) << a.status();
  ASSERT_TRUE(b.ok()) << b.status();
  EXPECT_GT(a->cache_budget_bytes, 0u);
  EXPECT_EQ(b->cache_budget_bytes, 0u);
  EXPECT_EQ(b->cache_hits, 0);
  EXPECT_EQ(a->cache_hits + a->cache_misses, b->cache_misses);
  EXPECT_LE(a->cache_misses, 48);  // the foray's scans, each decoded once
  EXPECT_GT(a->cache_hits, a->cache_misses);
  EXPECT_EQ(a->model_id, b->model_id);
}

TEST(TrainerTest, EveryStrategyTrains) {
  for (const char* strategy : {"vR", "vT", "vTR"}) {
    auto o = Tiny(Fresh(std::string("s_") + strategy), strategy);
    o.epochs = 1;
    o.steps_per_epoch = 2;
    auto result = Train(o);
    ASSERT_TRUE(result.ok()) << strategy << ": " << result.status();
    EXPECT_EQ(result->steps_done, 2);
  }
}

TEST(TrainerTest, BadOptionsFailBeforeTraining) {
  auto bad_strategy = Tiny(Fresh("bad1"), "vQ");
  EXPECT_THAT(std::string(ValidateTrainOptions(bad_strategy).message()),
              testing::HasSubstr("strategy"));
  auto no_foray = Tiny(Fresh("bad2"));
  no_foray.train_forays = {Fresh("missing")};
  EXPECT_FALSE(ValidateTrainOptions(no_foray).ok());

  const std::string empty = Fresh("empty_foray");
  fs::create_directories(empty + "/radar");
  std::ofstream(empty + "/radar.timestamps").flush();
  auto empty_foray = Tiny(Fresh("bad3"));
  empty_foray.train_forays = {empty};
  EXPECT_FALSE(ValidateTrainOptions(empty_foray).ok());

  const std::string short_dir = Fresh("short_foray");
  WriteTinyForay(short_dir, EvenTimes(6));  // 1.25 s: no partner 2..6 s away
  auto too_short = Tiny(Fresh("bad4"));
  too_short.train_forays = {short_dir};
  const auto status = ValidateTrainOptions(too_short);
  EXPECT_THAT(std::string(status.message()),
              testing::AllOf(testing::HasSubstr("too short"), testing::HasSubstr(short_dir)));
  too_short.strategy = "vR";
  EXPECT_TRUE(ValidateTrainOptions(too_short).ok());

  auto bad_device = Tiny(Fresh("bad5"));
  bad_device.device = "gpu";
  EXPECT_FALSE(ValidateTrainOptions(bad_device).ok());
  auto bad_preset = Tiny(Fresh("bad6"));
  bad_preset.preset = "huge";
  EXPECT_FALSE(ValidateTrainOptions(bad_preset).ok());
  auto bad_batch = Tiny(Fresh("bad7"));
  bad_batch.batch = 1;
  EXPECT_FALSE(ValidateTrainOptions(bad_batch).ok());
  EXPECT_FALSE(fs::exists(Fresh("bad7")));
  auto bad_cache = Tiny(Fresh("bad8"));
  bad_cache.cache_mb = -2;
  EXPECT_THAT(std::string(ValidateTrainOptions(bad_cache).message()),
              testing::HasSubstr("cache_mb"));

  auto bad_radius = Tiny(Fresh("bad9"));
  bad_radius.cross_drive_radius_m = -1;
  EXPECT_THAT(std::string(ValidateTrainOptions(bad_radius).message()),
              testing::HasSubstr("cross-drive radius"));
  auto no_poses = Tiny(Fresh("bad11"));  // tiny forays carry no ground truth
  no_poses.cross_drive_radius_m = 5;
  EXPECT_THAT(std::string(ValidateTrainOptions(no_poses).message()),
              testing::HasSubstr("need ground-truth poses"));
  auto bad_augment = Tiny(Fresh("bad10"));
  bad_augment.augment.contrast = 2;
  EXPECT_THAT(std::string(ValidateTrainOptions(bad_augment).message()),
              testing::HasSubstr("contrast"));
}

// The shipped recipe asks for cross-drive positives where it can: forays without
// ground-truth poses (a user's own radar-only drives) train on temporal positives alone.
TEST(TrainerTest, OptionalCrossDrivePositivesAreOffForForaysWithoutPoses) {
  const std::string out = Fresh("optional_cross");
  auto o = Tiny(out);
  o.epochs = 1;
  o.steps_per_epoch = 1;
  o.cross_drive_radius_m = 5;
  o.cross_drive_optional = true;
  auto result = Train(o);
  ASSERT_TRUE(result.ok()) << result.status();
  std::ifstream manifest(out + "/model.json");
  std::stringstream text;
  text << manifest.rdbuf();
  EXPECT_THAT(text.str(), testing::HasSubstr("\"strategy\""));
  EXPECT_THAT(text.str(), testing::Not(testing::HasSubstr("cross_drive")));
}


// Deterministic embedding of one fixed 32 × 32 image.
std::vector<float> EmbedProbe(const std::string& model_dir) {
  auto embedder = model::LoadEmbedder(model_dir, {.threads = 1});
  EXPECT_TRUE(embedder.ok()) << embedder.status();
  std::vector<float> image(32 * 32);
  for (size_t i = 0; i < image.size(); ++i) image[i] = static_cast<float>((i * 37 % 101) / 100.0);
  auto families = (*embedder)->Embed(image.data(), 1, {.deterministic_only = true});
  EXPECT_TRUE(families.ok()) << families.status();
  return families->front().deterministic;
}

double MaxDifference(const std::vector<float>& a, const std::vector<float>& b) {
  double worst = 0;
  for (size_t i = 0; i < a.size(); ++i) worst = std::max(worst, std::abs(double{a[i]} - b[i]));
  return worst;
}

// A run from --init-from starts at that model's weights: with a vanishing learning rate
// it embeds as the model does, while a run from random weights does not. The model it
// starts from is recorded, and a different network is refused naming the field.
TEST(TrainerTest, InitFromStartsFromAModelsWeightsAndChecksItsNetwork) {
  auto base = Tiny(Fresh("init_base"), "vT");
  base.epochs = 1;
  base.steps_per_epoch = 2;
  auto a = Train(base);
  ASSERT_TRUE(a.ok()) << a.status();

  const std::string out = Fresh("init_tuned");
  auto tuned = Tiny(out, "vT");
  tuned.epochs = 1;
  tuned.steps_per_epoch = 1;
  tuned.learning_rate = 1e-30;
  tuned.seed = 9;
  tuned.init_from = a->model_dir;
  ASSERT_TRUE(Train(tuned).ok());
  auto fresh = tuned;
  fresh.out_dir = Fresh("init_none");
  fresh.init_from.clear();
  ASSERT_TRUE(Train(fresh).ok());
  const auto reference = EmbedProbe(a->model_dir);
  EXPECT_LT(MaxDifference(EmbedProbe(out), reference), 1e-5);
  EXPECT_GT(MaxDifference(EmbedProbe(fresh.out_dir), reference), 1e-2);
  std::ifstream manifest(out + "/model.json");
  std::stringstream text;
  text << manifest.rdbuf();
  EXPECT_THAT(text.str(), testing::HasSubstr(a->model_id));

  auto other = tuned;
  other.out_dir = Fresh("init_other");
  other.dim = 8;
  EXPECT_THAT(std::string(ValidateTrainOptions(other).message()),
              testing::AllOf(testing::HasSubstr("init-from"),
                             testing::HasSubstr("dim is 16, this run trains 8")));
  other.dim = 0;
  other.init_from = Fresh("no_such_model");
  EXPECT_FALSE(ValidateTrainOptions(other).ok());
  // The shipped composite has two networks; the error names where one of them is.
  other.init_from = std::string(RADARPLACE_SOURCE_DIR) + "/models/default";
  EXPECT_THAT(std::string(ValidateTrainOptions(other).message()),
              testing::AllOf(testing::HasSubstr("a composite model has no single network"),
                             testing::HasSubstr("models/default/member-1")));
}

// --epochs 0 writes the network as the seed initialises it, with no step taken: it
// embeds as a run of one vanishing step does, another seed gives other weights, and
// the record says that nothing was trained.
TEST(TrainerTest, ZeroEpochsWritesTheInitialWeightsUntrained) {
  auto zero = Tiny(Fresh("zero"), "vT");
  zero.epochs = 0;
  int calls = 0;
  zero.on_step = [&](int, int64_t, double) { ++calls; };
  auto result = Train(zero);
  ASSERT_TRUE(result.ok()) << result.status();
  EXPECT_EQ(calls, 0);
  EXPECT_EQ(result->steps_done, 0);
  EXPECT_EQ(result->epochs_done, 0);
  EXPECT_TRUE(result->epoch_losses.empty());
  EXPECT_FALSE(result->initial.has_value());  // no validation pair: nothing scored
  EXPECT_FALSE(fs::exists(zero.out_dir + "/loss_curve.png"));  // no loss to draw

  auto vanishing = Tiny(Fresh("zero_vanishing"), "vT");
  vanishing.epochs = 1;
  vanishing.steps_per_epoch = 1;
  vanishing.learning_rate = 1e-30;
  ASSERT_TRUE(Train(vanishing).ok());
  auto other_seed = zero;
  other_seed.out_dir = Fresh("zero_other_seed");
  other_seed.seed = 6;
  ASSERT_TRUE(Train(other_seed).ok());
  const auto reference = EmbedProbe(zero.out_dir);
  EXPECT_LT(MaxDifference(EmbedProbe(vanishing.out_dir), reference), 1e-5);
  EXPECT_GT(MaxDifference(EmbedProbe(other_seed.out_dir), reference), 1e-2);

  std::ifstream in(zero.out_dir + "/model.json");
  const auto training = nlohmann::json::parse(in).at("training");
  EXPECT_EQ(training.at("epochs").get<int>(), 0);
  EXPECT_EQ(training.at("steps").get<int>(), 0);
  EXPECT_FALSE(training.contains("validation"));  // none was asked for

  auto negative = Tiny(Fresh("zero_negative"));
  negative.epochs = -1;
  EXPECT_THAT(std::string(ValidateTrainOptions(negative).message()),
              testing::AllOf(testing::HasSubstr("epochs: expected >= 0"),
                             testing::HasSubstr("got -1")));
}

// Look-alikes need poses to keep a batch's instances apart; the tiny foray has none.
TEST(TrainerTest, LookAlikeNegativesNeedPosesAndValidOptions) {
  auto o = Tiny(Fresh("look_alikes"), "vT");
  o.look_alikes.share = 0.5;
  EXPECT_THAT(std::string(ValidateTrainOptions(o).message()),
              testing::HasSubstr("look-alike negatives need the forays' ground-truth poses"));
  o.cross_drive_radius_m = 5;
  o.cross_drive_optional = true;
  EXPECT_THAT(std::string(ValidateTrainOptions(o).message()),
              testing::HasSubstr("has no ground-truth poses"));
  o.look_alikes.share = 1.5;
  EXPECT_THAT(std::string(ValidateTrainOptions(o).message()),
              testing::HasSubstr("look-alike share"));
}

}  // namespace
}  // namespace radarplace::train
