// How well a per-query score tells the queries a method answers wrongly from those it
// answers right: the area under the ROC curve of "score says miss" over a category's
// counted queries (miss_breakdown.h), i.e. the chance that a random miss scores above a
// random hit, ties counting one half. 0.5 is no information, 1 a perfect detector.
//
// What it answers: whether a threshold on the best candidate's distance (the map
// service's acceptance) or on the query family's width (its uncertainty gate) can reject
// the wrong answers, and whether the width adds anything the distance does not.
//
// Pure and thread-compatible.
#pragma once

#include <optional>
#include <vector>

#include "lib/eval/miss_breakdown.h"

namespace radarplace::eval {

// `score[q]` for every query (higher: more likely a miss). nullopt when the category has
// no miss or no hit (nothing to tell apart) or the sizes differ.
std::optional<double> MissDetectionAuroc(const std::vector<float>& score,
                                         const std::vector<QueryOutcome>& outcomes);

// Each query's distance to its answer (QueryOutcome::answer); +inf where none was scored.
std::vector<float> AnswerDistances(const MatrixInput& input,
                                   const std::vector<QueryOutcome>& outcomes);

}  // namespace radarplace::eval
