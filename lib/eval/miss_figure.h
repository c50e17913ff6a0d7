// Where a category's Recall@1 misses are: the map drive and the category's queries
// drawn from above, north up, each query coloured by its outcome (miss_breakdown.h),
// with a line from each miss answered farther than twice the boundary to its answer.
// Poses with a non-finite coordinate are left out.
//
// Thread-compatible.
#pragma once

#include <string>
#include <vector>

#include "absl/status/status.h"
#include "lib/eval/metrics.h"
#include "lib/eval/miss_breakdown.h"

namespace radarplace::eval {

// `outcomes` parallel to the input's queries (ClassifyRecallAtOne). Errors: a length
// that does not match (named), an unwritable path.
absl::Status WriteMissMapFigure(const MatrixInput& input,
                                const std::vector<QueryOutcome>& outcomes,
                                const std::string& title, const std::string& path);

}  // namespace radarplace::eval
