#include "server/stream_tracker.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "server/grpc_status.h"
#include "server/localizer.h"

namespace radarplace::server {
namespace {

// Distances from one scan (at each searched heading: the nearest counts) to the
// route's places, answered from the route index.
class ViewsScorer : public sequence::PlaceScorer {
 public:
  ViewsScorer(const place::RouteIndex& index, const std::vector<v1::Embedding>& views,
                 place::Rerank rank_by)
      : index_(index), views_(views), rank_by_(rank_by) {}

  absl::StatusOr<std::vector<sequence::ScoredPlace>> Nearest(int k) override {
    place::SearchOptions search;
    search.top_k = std::max(1, k);
    search.num_candidates = std::max(search.top_k, 25);
    search.rerank = rank_by_;
    auto found = SearchViews(index_, views_, search);
    if (!found.ok()) return found.status();
    std::vector<sequence::ScoredPlace> nearest;
    nearest.reserve(found->size());
    for (const ViewCandidate& c : *found) {
      nearest.push_back({c.candidate.place_id, RankDistance(c.candidate, rank_by_)});
    }
    return nearest;
  }

  absl::Status Score(const std::vector<int64_t>& places, std::vector<float>* out) override {
    out->assign(places.size(), std::numeric_limits<float>::infinity());
    std::vector<float> one;
    for (const v1::Embedding& e : views_) {
      if (absl::Status s = index_.Distances(e.mean().data(), e.variance().data(), places,
                                            rank_by_, &one);
          !s.ok()) {
        return s;
      }
      for (size_t i = 0; i < places.size(); ++i) (*out)[i] = std::min((*out)[i], one[i]);
    }
    return absl::OkStatus();
  }

 private:
  const place::RouteIndex& index_;
  const std::vector<v1::Embedding>& views_;
  place::Rerank rank_by_;
};

v1::TrackState ToProto(sequence::TrackState s) {
  switch (s) {
    case sequence::TrackState::kTracking: return v1::TRACK_STATE_TRACKING;
    case sequence::TrackState::kLost: return v1::TRACK_STATE_LOST;
    case sequence::TrackState::kOffRoute: return v1::TRACK_STATE_OFF_ROUTE;
  }
  return v1::TRACK_STATE_UNSPECIFIED;
}

}  // namespace

absl::Status StreamTracker::Track(const v1::LocalizeRequest& request, const RouteSnapshot& route,
                                  const std::vector<v1::Embedding>& views,
                                  const std::string& field, v1::LocalizeResponse* response) {
  if (route_id_.empty()) {
    route_id_ = request.route_id();
  } else if (request.route_id() != route_id_) {
    return absl::FailedPreconditionError(absl::StrCat(
        field, "route_id: this stream localizes on route ", QuoteUserString(route_id_), ", got ",
        QuoteUserString(request.route_id()), " (open a new stream for another route)"));
  }
  sequence::ScanInput scan;
  scan.route_id = route_id_;
  scan.timestamp_us = views.front().timestamp_us();
  std::optional<radar::ScanMotion> radar_motion;
  if (request.has_odometry()) {
    scan.odometry_m = request.odometry().distance_m();
    if (request.odometry().has_yaw_change()) {
      scan.yaw_change_rad = request.odometry().yaw_change_rad();
    }
  } else if (options_.decoders != nullptr && request.has_scan()) {
    radar_motion = odometry_.Next(request.scan());
    if (radar_motion) {
      scan.odometry_m = radar_motion->distance_m;
      scan.yaw_change_rad = radar_motion->yaw_change_rad;
      scan.odometry_estimated = true;
    }
  }
  auto sequence = sequences_->For(route);
  if (!sequence.ok()) return absl::OkStatus();  // no filter on this route: scan by scan
  if (sequence_ != *sequence) {
    // First message, or the route has a new version: a belief over the new places.
    auto created = sequence::SequenceFilter::Create((*sequence)->track, (*sequence)->model,
                                                    route_id_);
    if (!created.ok()) return created.status();
    filter_.emplace(std::move(*created));
    sequence_ = *sequence;
  }
  ViewsScorer scorer(*route.index, views, options_.rank_by);
  auto estimate = filter_->Step(scan, scorer);
  if (!estimate.ok()) {
    // The filter names the field ("odometry_m", "timestamp_us"); say which message.
    return absl::Status(estimate.status().code(),
                        absl::StrCat(field, estimate.status().message()));
  }
  auto place = route.index->GetPlaceInfo(estimate->place);
  if (!place.ok()) return place.status();
  v1::SequenceEstimate* out = response->mutable_estimate();
  out->set_place_index(static_cast<uint64_t>(estimate->place));
  out->set_run_name(place->run);
  out->set_timestamp_us(place->timestamp_us);
  out->mutable_pose()->set_x_m(estimate->pose.x);
  out->mutable_pose()->set_y_m(estimate->pose.y);
  out->mutable_pose()->set_yaw_rad(estimate->pose.yaw);
  out->set_direction(estimate->direction == sequence::Direction::kWith ? v1::TRACK_DIRECTION_WITH
                                                                       : v1::TRACK_DIRECTION_AGAINST);
  out->set_confidence(estimate->confidence);
  out->set_off_route(estimate->off_route);
  out->set_state(ToProto(estimate->state));
  out->set_global_search(estimate->global_search);
  out->set_scored_places(static_cast<uint32_t>(estimate->scored_places));
  if (radar_motion) {
    v1::Odometry* o = out->mutable_radar_odometry();
    o->set_distance_m(radar_motion->distance_m);
    o->set_yaw_change_rad(radar_motion->yaw_change_rad);
    o->set_has_yaw_change(true);
    out->set_radar_odometry_dropped(estimate->odometry_dropped);
  }

  std::string reason;
  if (estimate->state != sequence::TrackState::kTracking) {
    reason = absl::StrCat("sequence ", sequence::TrackStateName(estimate->state));
  } else if (estimate->confidence < options_.accept_confidence) {
    reason = absl::StrFormat("sequence confidence %.3f < %.3f", estimate->confidence,
                             options_.accept_confidence);
  }
  response->set_accepted(reason.empty());
  response->set_reason(reason);
  return absl::OkStatus();
}

}  // namespace radarplace::server
