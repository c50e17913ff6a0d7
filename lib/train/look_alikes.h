// Look-alike negatives (an addition to the paper): for every training scan, the scans of
// its area that an embedding finds most alike although their poses lie far apart.
//
// A random batch rarely holds two places that the network confuses, so the instance
// loss spends its negatives on pairs it already tells apart. Most same-direction misses
// of a trained model are such look-alikes: another stretch of road, 100 m or more from
// the query, whose scan embeds nearer than the right place's. Drawing a few of each
// instance's look-alikes into its batch makes the loss push exactly those apart.
//
// Torch-free; the trainer supplies the embeddings (batch_sampler.h draws the batches).
// Thread-compatible: the function touches only its arguments.
#pragma once

#include <vector>

#include "absl/status/statusor.h"
#include "lib/radar/ground_truth.h"

namespace radarplace::train {

struct LookAlikeOptions {
  double share = 0;               // of a batch's instances drawn as look-alikes; 0 = off
  double min_separation_m = 100;  // a look-alike's pose at least this far from the scan's
  int per_scan = 8;               // look-alikes kept per scan
  bool enabled() const { return share > 0; }
};

// Checks share in [0, 1), separation > 0 and per_scan in 1..256; errors name the option.
absl::Status ValidateLookAlikeOptions(const LookAlikeOptions& options);
// The share alone (BatchSampler::SetLookAlikes checks it too): 0 (off) to below 1.
absl::Status CheckLookAlikeShare(double share);

// For each of the n rows of `unit_embeddings` (n × dim, row-major, unit length), up to
// `per_scan` other rows of the same `area` whose pose lies at least `min_separation_m`
// away, by decreasing inner product (ties: the lower index first). Rows of an area with
// no such scan get an empty list. Errors: sizes that disagree with n and dim.
// Exhaustive within each area: 10,562 scans of d = 256 in two cities take 0.7 s on 2
// threads (bench/train/look_alikes_bench), where decoding the scans to embed them takes
// over two minutes.
absl::StatusOr<std::vector<std::vector<int>>> FindLookAlikes(
    const std::vector<float>& unit_embeddings, int dim, const std::vector<radar::Pose2D>& poses,
    const std::vector<int>& area, double min_separation_m, int per_scan, int threads);

}  // namespace radarplace::train
