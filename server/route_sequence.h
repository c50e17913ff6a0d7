// What a stream's sequence filter needs of a route, built once per route version and
// shared by every stream on it: the track (places cut into cells along their runs,
// twins across runs) and the observation model calibrated from the route's own places
// under the server's ranking (lib/sequence).
//
// Thread-safe: RouteSequences::For may be called concurrently; a RouteSequence is
// immutable.
#pragma once

#include <map>
#include <memory>
#include <mutex>
#include <string>

#include "absl/status/statusor.h"
#include "lib/place/route_index.h"
#include "lib/sequence/observation_model.h"
#include "lib/sequence/route_track.h"
#include "server/route_store.h"

namespace radarplace::server {

struct RouteSequence {
  uint64_t version = 0;
  std::shared_ptr<const sequence::RouteTrack> track;
  sequence::ObservationModel model;
};

// Builds the track and calibrates the observation model of one snapshot.
// FAILED_PRECONDITION when the route cannot carry a filter (too few places with poses,
// or distances that do not separate near from far places).
absl::StatusOr<std::shared_ptr<const RouteSequence>> BuildRouteSequence(
    const RouteSnapshot& route, place::Rerank rank_by);

class RouteSequences {
 public:
  explicit RouteSequences(place::Rerank rank_by) : rank_by_(rank_by) {}

  // The sequence of `route`'s version, built on first use (a failure is remembered for
  // that version too, so a route that cannot carry a filter costs one attempt).
  absl::StatusOr<std::shared_ptr<const RouteSequence>> For(const RouteSnapshot& route);

 private:
  struct Entry {
    uint64_t version = 0;
    absl::StatusOr<std::shared_ptr<const RouteSequence>> built;
  };
  place::Rerank rank_by_;
  std::mutex mutex_;  // guards entries_; builds run under it (one per route version)
  std::map<std::string, Entry> entries_;
};

}  // namespace radarplace::server
