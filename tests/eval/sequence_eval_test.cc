// The sequence filter and SeqSLAM through evaluation, on the simulator's tiny world
// (a query with an other-lane stretch, a U-turn and a reversed stretch).
#include <filesystem>
#include <fstream>

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include "gtest/gtest.h"
#include "lib/eval/run_method.h"
#include "lib/eval/sequence_eval.h"
#include "lib/sim/scenario.h"
#include "tests/eval/test_forays.h"

namespace radarplace::eval {
namespace {

// The tiny world once per machine (CTest runs each test in its own process).
const std::string& TinyWorld() {
  static const std::string* root = [] {
    auto* r = new std::string(::testing::TempDir() + "/radarplace_eval_tiny_world_v1");
    const int fd = ::open((*r + ".lock").c_str(), O_CREAT | O_RDWR, 0644);
    if (fd >= 0) ::flock(fd, LOCK_EX);
    if (!std::filesystem::exists(*r + "/complete")) {
      std::filesystem::remove_all(*r);
      sim::SimulationOptions o;
      o.out_dir = *r;
      o.preset = *sim::PresetByName("tiny");
      o.seed = 3;
      o.show_progress = false;
      auto s = sim::Simulate(o);
      if (s.ok()) std::ofstream(*r + "/complete") << "ok\n";
    }
    if (fd >= 0) ::close(fd);
    return r;
  }();
  return *root;
}

class SequenceEvalTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    auto map = radar::Foray::Open(TinyWorld() + "/map");
    auto query = radar::Foray::Open(TinyWorld() + "/query");
    ASSERT_TRUE(map.ok()) << map.status();
    ASSERT_TRUE(query.ok()) << query.status();
    testing::PoolingEmbedder embedder;
    EmbedForayOptions eo;
    eo.show_progress = false;
    map_embeddings_ = new ForayEmbeddings(*EmbedForay(*map, embedder, eo));
    auto qe = EmbedForay(*query, embedder, eo);
    ASSERT_TRUE(qe.ok());
    auto single = EvaluateEmbeddings(*map, *query, *map_embeddings_, *qe, place::Metric::kCosine,
                                     "pool", EvalOptions{});
    ASSERT_TRUE(single.ok()) << single.status();
    single_ = new MethodResult(std::move(*single));
  }
  static void TearDownTestSuite() {
    delete single_;
    delete map_embeddings_;
  }
  static MethodResult* single_;
  static ForayEmbeddings* map_embeddings_;
};
MethodResult* SequenceEvalTest::single_ = nullptr;
ForayEmbeddings* SequenceEvalTest::map_embeddings_ = nullptr;

TEST_F(SequenceEvalTest, FilterEstimateIsEveryQuerysTopCandidateAndBeatsSingleScans) {
  ASSERT_NE(single_, nullptr);
  SequenceEvalOptions so;
  auto seq = EvaluateSequence(*single_,
                              EmbeddingTeachScorer(*map_embeddings_, place::Metric::kCosine,
                                                   place::kDefaultVarianceFloor),
                              so, EvalOptions{});
  ASSERT_TRUE(seq.ok()) << seq.status();
  const MethodResult& r = seq->result;
  const int64_t nq = static_cast<int64_t>(r.query_poses.size());
  ASSERT_EQ(static_cast<int64_t>(seq->steps.size()), nq);
  const auto top = TopMatches(r.input(), 1);
  for (int64_t i = 0; i < nq; ++i) {
    EXPECT_EQ(top[i].front(), seq->steps[i].estimate.place) << "query " << i;
  }
  const double single_r1 = single_->evaluation.RecallN(Category::kAll)->recall.front();
  const double seq_r1 = r.evaluation.RecallN(Category::kAll)->recall.front();
  EXPECT_GE(seq_r1, single_r1) << "single " << single_r1 << ", sequence " << seq_r1;
  // Acceptance bookkeeping matches the steps.
  int64_t accepted = 0, correct = 0;
  for (const SequenceStep& s : seq->steps) {
    if (s.estimate.state == sequence::TrackState::kTracking && s.estimate.confidence >= 0.9) {
      ++accepted;
      correct += s.error_m <= 25;
    }
  }
  EXPECT_EQ(seq->summary.accepted, accepted);
  EXPECT_EQ(seq->summary.accepted_correct, correct);
  const std::string csv = ::testing::TempDir() + "/sequence_eval_test.csv";
  ASSERT_TRUE(WriteSequenceCsv(*seq, csv).ok());
  std::ifstream in(csv);
  std::string line;
  int lines = 0;
  while (std::getline(in, line)) ++lines;
  EXPECT_EQ(lines, nq + 1);
  // Deterministic: a second run gives the same matrix.
  auto again = EvaluateSequence(*single_,
                                EmbeddingTeachScorer(*map_embeddings_, place::Metric::kCosine,
                                                     place::kDefaultVarianceFloor),
                                so, EvalOptions{});
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again->result.distances, r.distances);
}

TEST_F(SequenceEvalTest, SeqSlamScoresTheSameMatrixShape) {
  ASSERT_NE(single_, nullptr);
  sequence::SeqSlamOptions o;
  o.window = 8;
  auto r = EvaluateSeqSlam(*single_, o, EvalOptions{});
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->distances.size(), single_->distances.size());
  EXPECT_EQ(r->evaluation.RecallN(Category::kAll)->num_queries,
            single_->evaluation.RecallN(Category::kAll)->num_queries);
  EXPECT_EQ(r->name, "SeqSLAM(pool)");
}

}  // namespace
}  // namespace radarplace::eval
