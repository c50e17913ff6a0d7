// The paper's figures (Fig. 3, 5–8) as PNGs: ground-truth, distance and match matrices
// over query × map scan indices, PR curves, Recall@N curves and the ablation bars.
// Matrices larger than the canvas are shown downsampled (area-averaged for the
// distance matrix; any true pair / match in a pixel's block marks the pixel).
//
// Thread-compatible.
#pragma once

#include <string>
#include <vector>

#include "absl/status/status.h"
#include "lib/eval/metrics.h"

namespace radarplace::eval {

// White where query i and map j are within `boundary_m` (the paper's Fig. 3a). With a
// category other than kAll, only that category's true pairs (the paper's Fig. 4).
absl::Status WriteGroundTruthFigure(const MatrixInput& input, double boundary_m,
                                    Category category, double rpt_max_heading_deg,
                                    const std::string& title, const std::string& path);

// The distance matrix (dark = close), non-finite entries (never scored) shown black.
absl::Status WriteDistanceFigure(const MatrixInput& input, const std::string& title,
                                 const std::string& path);

// Predicted matches (query, map) coloured green when inside `boundary_m` (true
// positives), red otherwise (false positives), on black.
struct MatchPair {
  int64_t query;
  int64_t map;
};
absl::Status WriteMatchFigure(const MatrixInput& input, const std::vector<MatchPair>& matches,
                              double boundary_m, const std::string& title,
                              const std::string& path);

// Matches at a distance threshold (every pair with distance ≤ t): the Recall@P figure.
std::vector<MatchPair> MatchesAtThreshold(const MatrixInput& input, float threshold);
// The N nearest map scans of every query: the Recall@N figure.
std::vector<MatchPair> MatchesTopN(const MatrixInput& input, int n);

struct NamedPr {
  std::string name;
  const PrSummary* pr;
};
absl::Status WritePrFigure(const std::vector<NamedPr>& curves, const std::string& title,
                           const std::string& path);

struct NamedRecallAtN {
  std::string name;
  const RecallAtNResult* recall;
};
absl::Status WriteRecallAtNFigure(const std::vector<NamedRecallAtN>& curves,
                                  const std::string& title, const std::string& path);

}  // namespace radarplace::eval
