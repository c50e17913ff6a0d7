// The paper's place-recognition metrics (paper §IV-C/D) on a full
// query×map distance matrix with ground-truth poses.
//
// Ground truth: query i and map scan j are the same place inside boundary b when the
// planar distance of their poses is ≤ b metres.
//
// Decomposition (paper §IV-D). A true pair is `rpt` (teach-and-repeat) when the heading
// difference |wrap(yaw_q − yaw_m)| is below `rpt_max_heading_deg`, else `rev` (revisit
// at another heading, e.g. backwards). To score one category, the true pairs of the
// OTHER category are masked out of the matrix: they count neither as ground truth nor as
// predictions. Category kAll masks nothing.
//
// Recall@N (boundary `recall_at_n_boundary_m`, 25 m): over the queries that have at least
// one unmasked true map scan, the fraction whose N nearest unmasked map scans include a
// true one, N = 1..max_n.
//
// Precision–recall (each boundary in `boundaries_m`): every unmasked pair is a sample,
// true if inside the boundary, predicted positive if its distance ≤ threshold t; the curve
// has one point per distinct finite distance. Non-finite distances (pairs a method never
// scored, e.g. Scan Context non-candidates) are never predicted but their true pairs
// still count in recall. From the curve:
//   Recall@P  max recall over points with precision ≥ P (0 if none);
//   F_β       max over points of (1+β²)·P·R/(β²·P + R), β ∈ {0.5, 1, 2};
//   AUC       trapezoidal area under precision(recall) with the point (R=0, P=1) added,
//             as sklearn.metrics.auc(recall, precision) over precision_recall_curve does;
//   AP        Σ (R_k − R_{k−1})·P_k, as sklearn.metrics.average_precision_score.
//
// All functions are pure and thread-compatible.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "lib/radar/ground_truth.h"

namespace radarplace::eval {

enum class Category { kAll, kRpt, kRev };
const char* CategoryName(Category c);  // "all", "rpt", "rev"
inline constexpr Category kAllCategories[] = {Category::kAll, Category::kRpt, Category::kRev};

struct EvalOptions {
  std::vector<double> boundaries_m = {25.0, 50.0};
  double recall_at_n_boundary_m = 25.0;
  int max_n = 25;
  std::vector<double> precisions = {0.50, 0.80, 0.95, 0.98, 0.99};
  double rpt_max_heading_deg = 90.0;
};

// A row-major nq×nm distance matrix (smaller = more similar) with the scans' poses.
struct MatrixInput {
  const float* distances = nullptr;
  const std::vector<radar::Pose2D>* query_poses = nullptr;
  const std::vector<radar::Pose2D>* map_poses = nullptr;
  int64_t num_queries() const { return static_cast<int64_t>(query_poses->size()); }
  int64_t num_map() const { return static_cast<int64_t>(map_poses->size()); }
};

// Pair state under (category, boundary): excluded by the mask, or a true / false pair.
enum class PairLabel : uint8_t { kMasked, kTrue, kFalse };
PairLabel LabelPair(const radar::Pose2D& q, const radar::Pose2D& m, Category category,
                    double boundary_m, double rpt_max_heading_deg);

struct PrPoint {
  float threshold = 0;  // predicted positive when distance ≤ threshold
  double precision = 0;
  double recall = 0;
};

struct PrSummary {
  double boundary_m = 0;
  Category category = Category::kAll;
  int64_t num_positives = 0;   // unmasked true pairs
  int64_t num_samples = 0;     // unmasked pairs
  std::vector<PrPoint> curve;  // ascending threshold
  std::vector<double> recall_at_p;  // parallel to EvalOptions::precisions
  std::vector<float> threshold_at_p;  // the threshold achieving recall_at_p (inf if none)
  double f0_5 = 0, f1 = 0, f2 = 0;
  double auc = 0;
  double average_precision = 0;
};

// The PR curve and its aggregates from raw (distance, is_true) samples.
PrSummary SummarisePr(std::vector<std::pair<float, bool>> samples, int64_t num_positives,
                      const std::vector<double>& precisions);

// PR for one category and boundary over the whole matrix.
PrSummary PrecisionRecall(const MatrixInput& input, Category category, double boundary_m,
                          const EvalOptions& options);

struct RecallAtNResult {
  Category category = Category::kAll;
  double boundary_m = 25.0;
  int64_t num_queries = 0;      // queries with at least one unmasked true map scan
  std::vector<double> recall;   // recall[N-1] for N = 1..max_n, in [0, 1]
};
RecallAtNResult RecallAtN(const MatrixInput& input, Category category, const EvalOptions& options);

// Everything for one method: Recall@N per category, PR per category × boundary.
struct Evaluation {
  EvalOptions options;
  std::vector<RecallAtNResult> recall_at_n;  // kAll, kRpt, kRev
  std::vector<PrSummary> pr;                 // category-major, then boundary
  const PrSummary* Pr(Category c, double boundary_m) const;
  const RecallAtNResult* RecallN(Category c) const;
};
Evaluation Evaluate(const MatrixInput& input, const EvalOptions& options = {});

// For each query, the indices of its `k` nearest map scans (finite distances only),
// nearest first; ties by index.
std::vector<std::vector<int64_t>> TopMatches(const MatrixInput& input, int k);

}  // namespace radarplace::eval
