#include "server/route_sequence.h"

#include <vector>

#include "spdlog/spdlog.h"

namespace radarplace::server {

absl::StatusOr<std::shared_ptr<const RouteSequence>> BuildRouteSequence(
    const RouteSnapshot& route, place::Rerank rank_by) {
  const place::RouteIndex& index = *route.index;
  const int64_t n = static_cast<int64_t>(index.size());
  std::vector<sequence::TrackPlace> places(n);
  for (int64_t i = 0; i < n; ++i) {
    auto p = index.GetPlaceInfo(i);
    if (!p.ok()) return p.status();
    places[i].run = std::move(p->run);
    places[i].timestamp_us = p->timestamp_us;
    places[i].pose = p->pose;
  }
  auto track = sequence::RouteTrack::Build(places);
  if (!track.ok()) return track.status();
  auto shared = std::make_shared<const sequence::RouteTrack>(std::move(*track));
  // Teach places as queries against their own route, in the ranking streams will use.
  const sequence::TeachScorer scorer = [&](int64_t anchor, const std::vector<int64_t>& ids,
                                           std::vector<float>* out) -> absl::Status {
    return index.PlaceDistances(anchor, ids, rank_by, out);
  };
  auto model = sequence::CalibrateObservation(*shared, scorer);
  if (!model.ok()) return model.status();
  auto out = std::make_shared<RouteSequence>();
  out->version = route.info.version();
  out->track = std::move(shared);
  out->model = std::move(*model);
  return std::shared_ptr<const RouteSequence>(std::move(out));
}

absl::StatusOr<std::shared_ptr<const RouteSequence>> RouteSequences::For(
    const RouteSnapshot& route) {
  std::lock_guard<std::mutex> lock(mutex_);
  const std::string& id = route.info.route_id();
  auto it = entries_.find(id);
  if (it != entries_.end() && it->second.version == route.info.version()) return it->second.built;
  Entry entry{route.info.version(), BuildRouteSequence(route, rank_by_)};
  if (entry.built.ok()) {
    spdlog::info("route {} version {}: sequence filter ready ({} cells, slope {:.3g})", id,
                 entry.version, (*entry.built)->track->num_cells(), (*entry.built)->model.beta);
  } else {
    spdlog::warn("route {} version {}: no sequence filter, streams answer scan by scan: {}", id,
                 entry.version, std::string(entry.built.status().message()));
  }
  entries_[id] = entry;
  return entry.built;
}

}  // namespace radarplace::server
