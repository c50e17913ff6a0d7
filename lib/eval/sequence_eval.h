// Sequence methods on an evaluated pair: the per-trajectory filter (lib/sequence) run
// along the query foray, and the SeqSLAM baseline, both scored with the paper's metrics
// so that tables can be made with and without them.
//
// The filter's result is a matrix like any method's: in row i the estimate's place has
// distance 1 − confidence, map places within the filter's confidence radius of it come
// next (nearest first: the same location seen by another run or in the other
// direction), and every other place 1 + its single-scan distance scaled into (0, 1];
// so the top candidate is the estimate, Recall@1 is the estimate's recall (in the rpt /
// rev split too, where the masked category's pairs drop out), the precision–recall
// curves sweep the confidence threshold, and Recall@N falls back to the single-scan
// order after the estimate's location. The filter scores the single-scan matrix row of each query
// through a PlaceScorer (global top-k and places near its hypotheses, as a server would).
//
// Thread-compatible.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "lib/eval/embed_foray.h"
#include "lib/eval/metrics.h"
#include "lib/eval/report.h"
#include "lib/place/distances.h"
#include "lib/radar/scan_odometry.h"
#include "lib/sequence/observation_model.h"
#include "lib/sequence/seqslam.h"
#include "lib/sequence/sequence_filter.h"

namespace radarplace::eval {

struct SequenceEvalOptions {
  sequence::TrackOptions track;
  sequence::ObservationOptions observation;
  sequence::FilterOptions filter;
  // Feed the filter odometry from the query's ground truth (distance and yaw change
  // between consecutive scans); otherwise timestamps only.
  bool odometry_from_ground_truth = false;
  // Otherwise, radar odometry per query scan (element i: the motion from scan i−1 to i,
  // lib/radar/foray_odometry.h), fed as estimated odometry; empty or nullopt elements:
  // timestamps only.
  std::vector<std::optional<radar::ScanMotion>> scan_odometry;
  double accept_confidence = 0.9;  // an estimate is accepted at this confidence or more
};

// One query scan's estimate.
struct SequenceStep {
  sequence::Estimate estimate;
  double error_m = 0;  // estimate's place to the query's ground truth
};

struct SequenceSummary {
  int64_t scans = 0;
  int64_t accepted = 0;          // tracking with confidence >= accept_confidence
  int64_t accepted_correct = 0;  // accepted and within the Recall@N boundary
  int64_t tracking = 0, lost = 0, off_route = 0;
  int64_t global_searches = 0;
  double mean_scored_places = 0;
  double accept_confidence = 0;
  double acceptance() const { return scans ? double(accepted) / scans : 0; }
  double precision() const { return accepted ? double(accepted_correct) / accepted : 0; }
};

struct SequenceResult {
  MethodResult result;
  SequenceSummary summary;
  std::vector<SequenceStep> steps;
  sequence::ObservationModel model;
};

// Distances of one map place, as a query, to other map places under `metric` (the
// families or deterministic embeddings the metric needs; `map_variance` replaces the
// stored variances when non-null, e.g. after shrinkage). Used to calibrate the filter.
sequence::TeachScorer EmbeddingTeachScorer(const ForayEmbeddings& map, place::Metric metric,
                                           float variance_floor,
                                           const std::vector<float>* map_variance = nullptr);

// Runs the filter along `single`'s query with `single`'s distances. Errors: calibration
// (a route too short, distances without place information), or filter input errors.
absl::StatusOr<SequenceResult> EvaluateSequence(const MethodResult& single,
                                                const sequence::TeachScorer& teach,
                                                const SequenceEvalOptions& options,
                                                const EvalOptions& eval_options);

// SeqSLAM over `base`'s distance matrix.
absl::StatusOr<MethodResult> EvaluateSeqSlam(const MethodResult& base,
                                             const sequence::SeqSlamOptions& options,
                                             const EvalOptions& eval_options);

// sequence.csv: one line per query scan with the estimate, its state and its error.
absl::Status WriteSequenceCsv(const SequenceResult& r, const std::string& path);

}  // namespace radarplace::eval
