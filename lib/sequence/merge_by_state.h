// Internal to lib/sequence: merging a belief's hypotheses that landed on the same state.
#pragma once

#include <algorithm>
#include <cstddef>
#include <vector>

namespace radarplace::sequence::internal {

// Sorts hypotheses by state and sums duplicates.
template <typename H>
void MergeByState(std::vector<H>* v) {
  std::sort(v->begin(), v->end(), [](const H& a, const H& b) { return a.state < b.state; });
  size_t w = 0;
  for (size_t r = 0; r < v->size(); ++r) {
    if (w > 0 && (*v)[w - 1].state == (*v)[r].state) {
      (*v)[w - 1].mass += (*v)[r].mass;
    } else {
      (*v)[w++] = (*v)[r];
    }
  }
  v->resize(w);
}

}  // namespace radarplace::sequence::internal
