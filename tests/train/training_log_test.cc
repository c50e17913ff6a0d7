// train_log.csv rows, the checkpoint's rows and scores, and the printed score: a category
// the validation pair has no query of reads as absent, not as a recall of 0.
#include "lib/train/training_log.h"

#include <gtest/gtest.h>

#include "lib/train/validation.h"

namespace radarplace::train {
namespace {

ValidationScore NoReversed() {
  ValidationScore s;
  s.recall1_all = s.recall1_rpt = 0.92;
  s.queries_all = s.queries_rpt = 188;
  return s;
}

StepRow Validated(const ValidationScore& v) {
  StepRow r;
  r.epoch = 3;
  r.step = 1999;
  r.loss = 0.5;
  r.images_per_s = 100;
  r.validated = true;
  r.validation = v;
  return r;
}

TEST(TrainingLogTest, AbsentCategoriesAreEmptyFieldsAndSaidSo) {
  EXPECT_EQ(CsvRow(Validated(NoReversed())), "3,1999,0.500000,100.00,0.920000,0.920000,\n");
  EXPECT_EQ(DescribeScore(NoReversed()), "Recall@1 0.9200 (rpt 0.9200, no reversed queries)");
  ValidationScore both = NoReversed();
  both.recall1_all = 0.9;
  both.recall1_rev = 0.75;
  both.queries_all = 200;
  both.queries_rev = 12;
  EXPECT_EQ(CsvRow(Validated(both)), "3,1999,0.500000,100.00,0.900000,0.920000,0.750000\n");
  EXPECT_EQ(DescribeScore(both), "Recall@1 0.9000 (rpt 0.9200, rev 0.7500)");
  ValidationScore reversed_only;
  reversed_only.recall1_all = reversed_only.recall1_rev = 0.5;
  reversed_only.queries_all = reversed_only.queries_rev = 10;
  EXPECT_EQ(DescribeScore(reversed_only),
            "Recall@1 0.5000 (no same-direction queries, rev 0.5000)");
  // Counts unknown (a record older than them): every recall is printed, as before.
  ValidationScore uncounted;
  uncounted.recall1_all = 0.8;
  EXPECT_EQ(CsvRow(Validated(uncounted)), "3,1999,0.500000,100.00,0.800000,0.000000,0.000000\n");
  EXPECT_EQ(DescribeScore(uncounted), "Recall@1 0.8000 (rpt 0.0000, rev 0.0000)");
}

TEST(TrainingLogTest, RowsAndScoresKeepTheirCountsThroughJson) {
  const StepRow back = RowFromJson(RowJson(Validated(NoReversed())));
  EXPECT_TRUE(back.validated);
  EXPECT_EQ(back.step, 1999);
  EXPECT_DOUBLE_EQ(back.validation.recall1_rpt, 0.92);
  EXPECT_EQ(back.validation.queries_all, 188);
  EXPECT_EQ(back.validation.queries_rev, 0);
  EXPECT_EQ(CsvRow(back), CsvRow(Validated(NoReversed())));  // a resumed log reads the same
  const ValidationScore score = ScoreFromJson(ScoreJson(NoReversed()));
  EXPECT_EQ(score.queries_rpt, 188);
  EXPECT_EQ(DescribeScore(score), DescribeScore(NoReversed()));
  // Records written before the counts still read.
  const StepRow old = RowFromJson(nlohmann::json::parse("[1, 249, 0.6, 50, 0.9, 0.95, 0.5]"));
  EXPECT_TRUE(old.validated);
  EXPECT_DOUBLE_EQ(old.validation.recall1_rev, 0.5);
  EXPECT_EQ(old.validation.queries_all, 0);
  const ValidationScore old_score = ScoreFromJson(
      nlohmann::json::parse(R"({"recall1_all": 0.9, "recall1_rpt": 0.95, "recall1_rev": 0.5})"));
  EXPECT_DOUBLE_EQ(old_score.recall1_rpt, 0.95);
  EXPECT_EQ(old_score.queries_all, 0);
  EXPECT_THROW(ScoreFromJson(nlohmann::json::parse(R"({"recall1_all": 0.9})")),
               nlohmann::json::exception);
}

}  // namespace
}  // namespace radarplace::train
