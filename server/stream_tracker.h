// One LocalizeStream's sequence filter: steps the route's filter with each scan's
// families (every heading the map service searched), fills the response's estimate
// and decides `accepted` from it.
//
// A stream localizes against one route; a message naming another route is refused
// (FAILED_PRECONDITION naming route_id) and so is bad odometry or a timestamp that does
// not increase (INVALID_ARGUMENT naming the field); the belief is left as it was. A new
// version of the route (an upload) restarts the belief on the new places.
//
// Thread-compatible: one stream, one thread.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "lib/sequence/sequence_filter.h"
#include "radarplace/v1/map.pb.h"
#include "server/route_sequence.h"
#include "server/route_store.h"
#include "server/stream_odometry.h"

namespace radarplace::server {

struct StreamTrackerOptions {
  place::Rerank rank_by = place::Rerank::kKl;
  // accepted ⇔ tracking with at least this confidence (docs/services.md).
  double accept_confidence = 0.9;
  // Radar odometry for scan requests without odometry (null: none, timestamps only).
  ScanDecoders* decoders = nullptr;
};

class StreamTracker {
 public:
  StreamTracker(RouteSequences* sequences, StreamTrackerOptions options)
      : sequences_(sequences), options_(options), odometry_(options.decoders) {}

  // The model's image geometry, for radar odometry of scan requests (0: unknown).
  void SetScanGeometry(int width, double metres_per_pixel) {
    odometry_.SetGeometry(width, metres_per_pixel);
  }

  // Steps the filter with one message's families (as driven first) and sets
  // response->estimate and accepted/reason. A route the filter cannot be calibrated for
  // leaves the response as the single-scan rule made it.
  absl::Status Track(const v1::LocalizeRequest& request, const RouteSnapshot& route,
                     const std::vector<v1::Embedding>& views, const std::string& field,
                     v1::LocalizeResponse* response);

  // Bytes of per-stream state (the belief), beyond the shared route sequence.
  size_t MemoryBytes() const {
    return (filter_ ? filter_->MemoryBytes() : 0) + odometry_.MemoryBytes();
  }

 private:
  RouteSequences* sequences_;
  StreamTrackerOptions options_;
  std::string route_id_;  // the stream's route, fixed by its first message
  std::shared_ptr<const RouteSequence> sequence_;
  std::optional<sequence::SequenceFilter> filter_;
  StreamOdometry odometry_;
};

}  // namespace radarplace::server
