// Shared by the sequence filter's tests: a filter over a synthetic route, and a stream
// stepped through it with the synthetic scorer.
#pragma once

#include <cstdint>
#include <vector>

#include "gtest/gtest.h"
#include "lib/sequence/sequence_filter.h"
#include "tests/sequence/synthetic_route.h"

namespace radarplace::sequence::testing {

constexpr int64_t kT0 = 2'000'000'000;

inline SequenceFilter NewFilter(const Fixture& f, FilterOptions o = {}) {
  auto filter = SequenceFilter::Create(f.track, f.model, "r", o);
  EXPECT_TRUE(filter.ok()) << filter.status();
  return std::move(*filter);
}

// Steps through the stream; query ids are the scan's position so noise differs per scan.
inline std::vector<Estimate> RunStream(SequenceFilter& filter, const Fixture& f,
                                        const std::vector<StreamScan>& stream, double noise = 0.15,
                                        uint64_t first_id = 0) {
  std::vector<Estimate> out;
  for (size_t k = 0; k < stream.size(); ++k) {
    SyntheticScorer scorer(&f.places, stream[k].truth, first_id + k, noise);
    auto e = filter.Step(stream[k].input, scorer);
    EXPECT_TRUE(e.ok()) << e.status();
    if (!e.ok()) break;
    out.push_back(*e);
  }
  return out;
}

inline bool Accepted(const Estimate& e) { return e.state == TrackState::kTracking && e.confidence >= 0.9; }

}  // namespace radarplace::sequence::testing
