// Distractor places for recall benchmarks at fleet scale: the families a model gives
// scans of *other* simulated cities, none of which can be a right answer for a query of
// the world under test. A route of 100k places is then the world's own map plus ~99k
// real (simulated, model-made) families that an approximate index must not confuse with
// it — a harder test than synthetic vectors, whose statistics no network produces.
//
// Scans are rendered in memory (no PNG files), converted to the model's Cartesian input
// exactly as a foray's scans are, and embedded with content-derived dropout masks. The
// result can be cached in a file keyed by the model id, the seed and the count, since
// rendering 100k scans takes most of an hour on two cores.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "lib/model/embedder.h"

namespace radarplace::bench {

struct DistractorFamilies {
  int dim = 0;
  int64_t rows = 0;
  std::vector<float> mean;      // rows × dim
  std::vector<float> variance;  // rows × dim
};

struct DistractorOptions {
  int64_t count = 0;        // families wanted
  uint64_t first_seed = 0;  // cities first_seed, first_seed + 1, … (benchmark preset)
  int threads = 2;          // render workers
  std::string cache;        // file to read from / write to; empty: no cache
  bool show_progress = true;
};

// Renders every foray of as many benchmark-preset cities as `count` scans need and
// embeds them. A cache whose model id, seed and count match is read instead; a cache
// that does not match (or is damaged) is rebuilt and overwritten.
absl::StatusOr<DistractorFamilies> MakeDistractorFamilies(model::Embedder& embedder,
                                                          const DistractorOptions& options);

}  // namespace radarplace::bench
