// INTERNAL (libtorch). Mining look-alike negatives (look_alikes.h) for a training run:
// every anchor of the sampler embedded as driven (no roll, no offset, the head without
// dropout, unit length) by `net`, then each one's far look-alikes found.
//
// Not thread-safe with other uses of `net` (it switches it to eval mode and back).
#pragma once

#include <vector>

#include "absl/status/statusor.h"
#include "lib/model/networks.h"
#include "lib/radar/foray.h"
#include "lib/train/batch_sampler.h"
#include "lib/train/look_alikes.h"

namespace radarplace::train {

// Lists for BatchSampler::SetLookAlikes, indexed like sampler.anchors(). The sampler
// must have cross-drive poses. Errors: an unreadable scan (naming it). With
// `show_progress`, one line on stderr says what was found and how long it took.
absl::StatusOr<std::vector<std::vector<int>>> MineLookAlikes(
    model::EmbeddingNetImpl& net, const std::vector<radar::Foray>& forays,
    const BatchSampler& sampler, const model::NetworkConfig& config,
    const LookAlikeOptions& options, int threads, bool show_progress);

}  // namespace radarplace::train
