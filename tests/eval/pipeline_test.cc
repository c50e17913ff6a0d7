// End to end on hand-made forays: embed/describe, score, and write every output.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "absl/strings/str_join.h"
#include "gtest/gtest.h"
#include "lib/eval/run_method.h"
#include "lib/radar/cartesian.h"
#include "tests/common/scratch_dir.h"
#include "tests/eval/test_forays.h"

namespace radarplace::eval {
namespace {

class PipelineTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = new std::string(testing::CachedMapAndQuery());
  }
  static void TearDownTestSuite() { delete root_; }

  // Both forays, embedded as driven by the test embedder.
  struct Embedded {
    radar::Foray map, query;
    ForayEmbeddings map_embeddings, query_embeddings;
  };
  static absl::StatusOr<Embedded> OpenAndEmbed() {
    auto map = radar::Foray::Open(*root_ + "/map");
    if (!map.ok()) return map.status();
    auto query = radar::Foray::Open(*root_ + "/query");
    if (!query.ok()) return query.status();
    testing::PoolingEmbedder embedder;
    EmbedForayOptions eo;
    eo.show_progress = false;
    auto me = EmbedForay(*map, embedder, eo);
    if (!me.ok()) return me.status();
    auto qe = EmbedForay(*query, embedder, eo);
    if (!qe.ok()) return qe.status();
    return Embedded{std::move(*map), std::move(*query), std::move(*me), std::move(*qe)};
  }
  static std::string* root_;
};
std::string* PipelineTest::root_ = nullptr;

TEST_F(PipelineTest, EmbedForayMatchesOneByOneConversion) {
  auto foray = radar::Foray::Open(*root_ + "/map");
  ASSERT_TRUE(foray.ok()) << foray.status();
  testing::PoolingEmbedder embedder;
  EmbedForayOptions o;
  o.batch_size = 7;  // 30 scans: several batches and a short last one
  o.show_progress = false;
  auto e = EmbedForay(*foray, embedder, o);
  ASSERT_TRUE(e.ok()) << e.status();
  EXPECT_EQ(e->rows, 30);
  EXPECT_EQ(e->dim, 64);
  ASSERT_EQ(e->mean.size(), 30u * 64);
  ASSERT_EQ(e->variance.size(), 30u * 64);
  // Scan 11 converted and embedded on its own gives the same vector.
  auto scan = foray->ReadScan(11);
  ASSERT_TRUE(scan.ok());
  radar::CartesianGeometry g{64, 2.0};
  radar::PolarToCartesian conv(g, scan->num_azimuths(), scan->num_bins, scan->range_resolution_m,
                               scan->azimuths_rad[0], scan->azimuths_rad[1] - scan->azimuths_rad[0]);
  auto single = embedder.Embed(conv.Convert(*scan).data(), 1, {});
  ASSERT_TRUE(single.ok());
  for (int k = 0; k < 64; ++k) EXPECT_FLOAT_EQ(e->deterministic[11 * 64 + k], (*single)[0].deterministic[k]);
}

TEST_F(PipelineTest, EmbeddingsAndScanContextLocaliseAndWriteOutputs) {
  auto in = OpenAndEmbed();
  ASSERT_TRUE(in.ok()) << in.status();
  radar::Foray* map = &in->map;
  radar::Foray* query = &in->query;
  const ForayEmbeddings* me = &in->map_embeddings;
  const ForayEmbeddings* qe = &in->query_embeddings;
  EvalOptions options;
  auto kl = EvaluateEmbeddings(*map, *query, *me, *qe, place::Metric::kKl, "KL-test", options);
  ASSERT_TRUE(kl.ok()) << kl.status();
  const RecallAtNResult* rpt = kl->evaluation.RecallN(Category::kRpt);
  const RecallAtNResult* rev = kl->evaluation.RecallN(Category::kRev);
  ASSERT_TRUE(rpt && rev);
  EXPECT_EQ(rpt->num_queries, 20);
  EXPECT_EQ(rev->num_queries, 10);
  // The pooled image is not rotation invariant, but on the repeat it is near-identical.
  EXPECT_GE(rpt->recall[0], 0.8);
  // Shrinkage is named in the report's notes. The test embedder gives every dimension
  // the same variance, so shrinking leaves its divergences as they were; zeroing half
  // the map's variances makes shrinkage matter.
  auto shrunk = EvaluateEmbeddings(*map, *query, *me, *qe, place::Metric::kKl, "KL-shrunk", options,
                                   place::kDefaultVarianceFloor, 4.0);
  ASSERT_TRUE(shrunk.ok()) << shrunk.status();
  EXPECT_EQ(shrunk->distances, kl->distances);
  EXPECT_NE(absl::StrJoin(shrunk->notes, "\n").find("4 pseudo-samples (T = 24)"), std::string::npos)
      << absl::StrJoin(shrunk->notes, "\n");
  ForayEmbeddings uneven = *me;
  for (size_t k = 0; k < uneven.variance.size(); k += 2) uneven.variance[k] = 0.0f;
  auto raw_uneven = EvaluateEmbeddings(*map, *query, uneven, *qe, place::Metric::kKl, "raw",
                                       options);
  auto shrunk_uneven = EvaluateEmbeddings(*map, *query, uneven, *qe, place::Metric::kKl, "shrunk",
                                          options, place::kDefaultVarianceFloor, 4.0);
  ASSERT_TRUE(raw_uneven.ok() && shrunk_uneven.ok());
  EXPECT_NE(shrunk_uneven->distances, raw_uneven->distances);
  // Removing the variance scale: map places widened ×2 and narrowed ×0.5 in turn (so the
  // map's geometric-mean variance, the common scale, stays) change raw KL but not the
  // normalized one, which keeps only each family's shape.
  ForayEmbeddings widened = *me;
  for (int64_t r = 0; r + 1 < widened.rows; r += 2) {
    for (int k = 0; k < widened.dim; ++k) {
      widened.variance[r * widened.dim + k] *= 2.0f;
      widened.variance[(r + 1) * widened.dim + k] *= 0.5f;
    }
  }
  auto raw_widened = EvaluateEmbeddings(*map, *query, widened, *qe, place::Metric::kKl, "raw",
                                        options);
  auto norm = EvaluateEmbeddings(*map, *query, *me, *qe, place::Metric::kKl, "n", options,
                                 place::kDefaultVarianceFloor, 0.0, true);
  auto norm_widened = EvaluateEmbeddings(*map, *query, widened, *qe, place::Metric::kKl, "nw",
                                         options, place::kDefaultVarianceFloor, 0.0, true);
  ASSERT_TRUE(raw_widened.ok() && norm.ok() && norm_widened.ok());
  EXPECT_NE(raw_widened->distances, kl->distances);
  ASSERT_EQ(norm->distances.size(), norm_widened->distances.size());
  for (size_t k = 0; k < norm->distances.size(); ++k) {
    ASSERT_NEAR(norm->distances[k], norm_widened->distances[k],
                1e-4 * std::max(1.0f, norm->distances[k])) << k;
  }
  EXPECT_NE(absl::StrJoin(norm->notes, "\n").find("geometric-mean variance"), std::string::npos);
  ForayEmbeddings no_samples = *me;
  no_samples.samples = 0;
  EXPECT_FALSE(EvaluateEmbeddings(*map, *query, no_samples, *qe, place::Metric::kKl, "x", options,
                                  place::kDefaultVarianceFloor, 4.0)
                   .ok());

  baseline::ScanContextOptions sc;
  sc.num_candidates = 10;
  auto sc_result = EvaluateScanContext(*map, *query, sc, options, "SC", 2, false);
  ASSERT_TRUE(sc_result.ok()) << sc_result.status();
  // Scan Context is rotation invariant: it localises the backwards drive too.
  EXPECT_GE(sc_result->evaluation.RecallN(Category::kRpt)->recall[0], 0.8);
  EXPECT_GE(sc_result->evaluation.RecallN(Category::kRev)->recall[0], 0.6);

  const std::string out = radarplace::testing_util::ScratchPath("eval_pipeline_out");
  ASSERT_TRUE(WriteEvalOutputs(*kl, out).ok());
  std::ifstream mj(out + "/metrics.json");
  const nlohmann::json j = nlohmann::json::parse(mj);
  EXPECT_EQ(j["recall_at_n"]["rpt"].size(), 25u);
  EXPECT_EQ(j["boundaries_m"], nlohmann::json({25.0, 50.0}));
  EXPECT_TRUE(j["recall_at_p"]["rev"]["50"].contains("99"));
  EXPECT_TRUE(j["f_scores"]["all"]["25"].contains("f0.5"));
  EXPECT_TRUE(j["auc"]["rpt"].contains("25"));
  for (Category c : kAllCategories) {
    // The breakdown's misses are exactly the queries Recall@1 did not find.
    const auto& m = j["recall_at_1_misses"][CategoryName(c)];
    const RecallAtNResult* rn = kl->evaluation.RecallN(c);
    EXPECT_EQ(m["misses"].get<int64_t>(), rn->num_queries - std::llround(rn->recall[0] *
                                                                         rn->num_queries))
        << CategoryName(c);
    EXPECT_EQ(m["misses"].get<int64_t>(), m["answered_by_other_category"].get<int64_t>() +
                                              m["answer_near"].get<int64_t>() +
                                              m["answer_far"].get<int64_t>());
    // The test embedder gives every family the same width, so it tells nothing: 0.5
    // wherever there are misses and hits to tell apart.
    const auto& d = j["miss_detection_auroc"][CategoryName(c)];
    const int64_t misses = m["misses"].get<int64_t>();
    if (misses > 0 && misses < rn->num_queries) {
      EXPECT_DOUBLE_EQ(d["query_uncertainty"].get<double>(), 0.5) << CategoryName(c);
      EXPECT_TRUE(d["answer_distance"].is_number()) << CategoryName(c);
    } else {
      EXPECT_TRUE(d["query_uncertainty"].is_null()) << CategoryName(c);
    }
  }
  ASSERT_EQ(kl->query_uncertainty.size(), 30u);
  std::ifstream csv(out + "/matches.csv");
  std::string line;
  std::getline(csv, line);
  EXPECT_EQ(line, "query_timestamp,rank,map_timestamp,distance");
  int rows = 0;
  while (std::getline(csv, line)) ++rows;
  EXPECT_EQ(rows, 30 * 25);
  for (const char* f : {"ground_truth", "ground_truth_rpt", "ground_truth_rev", "distance_matrix",
                        "matches_recall_at_p80", "matches_recall_at_n25", "pr_curves", "recall_at_n"}) {
    const cv::Mat img = cv::imread(out + "/" + f + ".png");
    EXPECT_FALSE(img.empty()) << f;
    EXPECT_GT(img.cols, 200) << f;
  }
  std::ifstream report(out + "/report.md");
  const std::string report_text((std::istreambuf_iterator<char>(report)),
                                std::istreambuf_iterator<char>());
  EXPECT_NE(report_text.find("## Recall@1 misses at 25 m"), std::string::npos);
  EXPECT_NE(report_text.find("## Telling misses from hits"), std::string::npos);

  const std::string ab = radarplace::testing_util::ScratchPath("eval_pipeline_ablation");
  ASSERT_TRUE(WriteAblationOutputs({&*kl, &*sc_result}, ab, "test").ok());
  std::ifstream md(ab + "/ablation.md");
  std::stringstream ss;
  ss << md.rdbuf();
  EXPECT_NE(ss.str().find("| KL-test |"), std::string::npos);
  EXPECT_NE(ss.str().find("| SC |"), std::string::npos);
  EXPECT_FALSE(cv::imread(ab + "/ablation_recall_at_p.png").empty());
}

// The expected cosine distance scores families, and a wider place lies farther by half
// its added spread.
TEST_F(PipelineTest, ExpectedCosineScoresTheFamiliesAndCountsWidthAsDistance) {
  auto in = OpenAndEmbed();
  ASSERT_TRUE(in.ok()) << in.status();
  auto score = [&](const ForayEmbeddings& map_embeddings, const std::string& name) {
    return EvaluateEmbeddings(in->map, in->query, map_embeddings, in->query_embeddings,
                              place::Metric::kExpectedCosine, name, EvalOptions{});
  };
  auto e = score(in->map_embeddings, "E");
  ASSERT_TRUE(e.ok()) << e.status();
  EXPECT_EQ(e->method, "expected_cosine");
  EXPECT_GE(e->evaluation.RecallN(Category::kRpt)->recall[0], 0.8);
  // It divides by nothing, so no floor is named.
  EXPECT_EQ(absl::StrJoin(e->notes, "\n").find("variance floor"), std::string::npos);
  // Widening map place r by a total variance of Δ moves every query Δ/2 away from it.
  ForayEmbeddings widened = in->map_embeddings;
  std::vector<double> added(widened.rows, 0.0);
  for (int64_t r = 0; r < widened.rows; r += 3) {
    for (int k = 0; k < widened.dim; ++k) {
      float& v = widened.variance[r * widened.dim + k];
      added[r] += v;  // doubled
      v *= 2.0f;
    }
  }
  auto w = score(widened, "W");
  ASSERT_TRUE(w.ok()) << w.status();
  const int64_t m = widened.rows;
  for (size_t k = 0; k < e->distances.size(); ++k) {
    ASSERT_NEAR(w->distances[k] - e->distances[k], 0.5 * added[k % m], 1e-4) << k;
  }
}

// Heading search: a query's distance to a place is the nearest over its headings, which
// finds the reversed stretch with an embedding that is not rotation-invariant.
TEST_F(PipelineTest, HeadingSearchTakesTheNearestHeadingAndFindsReversedPlaces) {
  auto map = radar::Foray::Open(*root_ + "/map");
  auto query = radar::Foray::Open(*root_ + "/query");
  ASSERT_TRUE(map.ok() && query.ok());
  testing::PoolingEmbedder embedder;
  EmbedForayOptions eo;
  eo.show_progress = false;
  eo.deterministic_only = true;
  auto me = EmbedForay(*map, embedder, eo);
  auto plain = EmbedForay(*query, embedder, eo);
  eo.search.headings = 2;
  auto turned = EmbedForay(*query, embedder, eo);
  ASSERT_TRUE(me.ok() && plain.ok() && turned.ok());
  ASSERT_EQ(turned->rows, plain->rows);
  ASSERT_EQ(turned->deterministic.size(), 2 * plain->deterministic.size());
  const int d = plain->dim;
  for (int64_t q = 0; q < plain->rows; ++q) {  // heading 0 is the scan as driven
    for (int k = 0; k < d; ++k) {
      EXPECT_EQ(turned->deterministic[(2 * q) * d + k], plain->deterministic[q * d + k]);
    }
  }
  EvalOptions options;
  auto one = EvaluateEmbeddings(*map, *query, *me, *plain, place::Metric::kCosine, "h1", options);
  auto two = EvaluateEmbeddings(*map, *query, *me, *turned, place::Metric::kCosine, "h2", options);
  ASSERT_TRUE(one.ok() && two.ok()) << two.status();
  const int64_t nm = me->rows;
  for (int64_t q = 0; q < plain->rows; ++q) {
    for (int64_t m = 0; m < nm; ++m) {
      const float back = place::CosineDistance(&turned->deterministic[(2 * q + 1) * d],
                                               &me->deterministic[m * d], d);
      // The matrix comes from BLAS, the check from a plain loop: equal to float rounding.
      EXPECT_NEAR(two->distances[q * nm + m], std::min(one->distances[q * nm + m], back), 1e-5);
    }
  }
  const double rev_one = one->evaluation.RecallN(Category::kRev)->recall[0];
  const double rev_two = two->evaluation.RecallN(Category::kRev)->recall[0];
  EXPECT_GT(rev_two, rev_one + 0.3) << rev_one << " -> " << rev_two;
  auto bad = eo;
  bad.search.headings = 3;
  EXPECT_FALSE(EmbedForay(*query, embedder, bad).ok());
  bad.search.headings = 2;
  bad.search.lateral_m = 0.2;  // under one pixel of the model's image
  EXPECT_FALSE(EmbedForay(*query, embedder, bad).ok());
  EXPECT_FALSE(EvaluateEmbeddings(*map, *query, *turned, *plain, place::Metric::kCosine, "x",
                                  options).ok());  // the map is embedded as driven
}

TEST_F(PipelineTest, MissingGroundTruthIsAnError) {
  const std::string dir = radarplace::testing_util::ScratchDir("eval_no_gt");
  std::filesystem::copy(*root_ + "/map", dir, std::filesystem::copy_options::recursive);
  std::filesystem::remove_all(dir + "/gps");
  auto bare = radar::Foray::Open(dir);
  auto map = radar::Foray::Open(*root_ + "/map");
  ASSERT_TRUE(bare.ok() && map.ok());
  auto r = EvaluateScanContext(*map, *bare, {}, {}, "SC", 1, false);
  EXPECT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("ground truth"), std::string::npos);
}

}  // namespace
}  // namespace radarplace::eval
