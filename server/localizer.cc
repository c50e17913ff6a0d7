#include "server/localizer.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "lib/place/family_bounds.h"
#include "server/calibration.h"
#include "server/grpc_status.h"
#include "server/scan_context_descriptor.h"

namespace radarplace::server {

absl::Status ValidateFamily(const v1::Embedding& embedding, const std::string& model_id, int dim,
                            const std::string& field) {
  if (embedding.model_id().empty()) {
    return absl::InvalidArgumentError(absl::StrCat(field, ".model_id: empty"));
  }
  if (embedding.model_id() != model_id) {
    return absl::FailedPreconditionError(absl::StrCat(field, ".model_id: route uses model \"",
                                                      model_id, "\", got ",
                                                      QuoteUserString(embedding.model_id())));
  }
  if (embedding.mean_size() != dim) {
    return absl::InvalidArgumentError(absl::StrCat(field, ".mean: expected ", dim,
                                                   " floats, got ", embedding.mean_size()));
  }
  if (embedding.variance_size() != dim) {
    return absl::InvalidArgumentError(
        absl::StrCat(field, ".variance: expected ", dim, " floats, got ",
                     embedding.variance_size(), " (a family is needed for KL ranking)"));
  }
  if (absl::Status s = place::CheckFamily(embedding.mean().data(), embedding.variance().data(),
                                         dim, field + ".");
      !s.ok()) {
    return s;
  }
  if (embedding.has_scan_context()) {
    return CheckScanContext(embedding.scan_context(), field + ".scan_context");
  }
  return absl::OkStatus();
}

float RankDistance(const place::Candidate& c, place::Rerank rank_by) {
  return rank_by == place::Rerank::kKl ? c.kl : c.cosine_distance;
}

absl::StatusOr<std::vector<ViewCandidate>> SearchViews(
    const place::RouteIndex& index, const std::vector<v1::Embedding>& views,
    const place::SearchOptions& search) {
  std::vector<ViewCandidate> merged;
  for (const v1::Embedding& query : views) {
    auto found = index.Search(query.mean().data(), query.variance().data(), search);
    if (!found.ok()) return found.status();
    for (place::Candidate& c : *found) {
      auto same = std::find_if(merged.begin(), merged.end(), [&](const ViewCandidate& f) {
        return f.candidate.place_id == c.place_id;
      });
      const float d = RankDistance(c, search.rerank);
      if (same == merged.end()) {
        merged.push_back({std::move(c), query.quarter_turns(), query.lateral_offset_m(), {}});
      } else if (d < RankDistance(same->candidate, search.rerank)) {  // ties: earlier view
        *same = {std::move(c), query.quarter_turns(), query.lateral_offset_m(), {}};
      }
    }
  }
  std::sort(merged.begin(), merged.end(), [&](const ViewCandidate& a, const ViewCandidate& b) {
    const float da = RankDistance(a.candidate, search.rerank);
    const float db = RankDistance(b.candidate, search.rerank);
    return da != db ? da < db : a.candidate.place_id < b.candidate.place_id;
  });
  if (merged.size() > static_cast<size_t>(search.top_k)) merged.resize(search.top_k);
  return merged;
}

absl::Status RerankWithScanContext(const place::RouteIndex& index,
                                   const v1::ScanContextDescriptor& query,
                                   const ScanContextRerank& rerank, place::Rerank rank_by,
                                   std::vector<ViewCandidate>* candidates) {
  const size_t k = std::min(candidates->size(), static_cast<size_t>(std::max(0, rerank.candidates)));
  if (k == 0) return absl::OkStatus();
  auto query_sc = DecodeScanContext(query);
  if (!query_sc.ok()) return query_sc.status();
  std::vector<int64_t> ids(k);
  for (size_t c = 0; c < k; ++c) ids[c] = (*candidates)[c].candidate.place_id;
  std::vector<std::string> stored;
  if (absl::Status s = index.ScanContexts(ids, &stored); !s.ok()) return s;
  std::vector<double> score(k);
  for (size_t c = 0; c < k; ++c) {
    ViewCandidate& v = (*candidates)[c];
    double sc = baseline::kMaxScanContextDistance;  // no comparable descriptor
    if (!stored[c].empty()) {
      v1::ScanContextDescriptor place;
      if (!place.ParseFromString(stored[c])) {
        return absl::InternalError(absl::StrCat("place ", ids[c], ": stored scan context does not parse"));
      }
      if (ComparableScanContexts(query, place)) {
        auto place_sc = DecodeScanContext(place);
        if (!place_sc.ok()) return place_sc.status();
        sc = baseline::ScanContextDistance(*query_sc, *place_sc).distance;
        v.scan_context_distance = sc;
      }
    }
    score[c] = baseline::ScanContextRerankedDistance(RankDistance(v.candidate, rank_by), sc,
                                                     rerank.weight);
  }
  std::vector<size_t> order(k);
  for (size_t c = 0; c < k; ++c) order[c] = c;
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return score[a] < score[b]; });
  std::vector<ViewCandidate> shortlist;
  shortlist.reserve(k);
  for (size_t c : order) shortlist.push_back(std::move((*candidates)[c]));
  std::move(shortlist.begin(), shortlist.end(), candidates->begin());
  return absl::OkStatus();
}

absl::StatusOr<v1::LocalizeResponse> LocalizeFamily(const RouteSnapshot& route,
                                                    const std::vector<v1::Embedding>& views,
                                                    uint32_t top_k,
                                                    int num_candidates,
                                                    const DefaultThresholds& defaults,
                                                    place::Rerank rank_by,
                                                    const ScanContextRerank& scan_context) {
  if (views.empty()) return absl::InternalError("LocalizeFamily: no query family");
  if (top_k == 0) top_k = kDefaultTopK;
  if (top_k > kMaxTopK) {
    return absl::InvalidArgumentError(absl::StrCat("top_k: expected 0..", kMaxTopK, ", got ", top_k));
  }
  const v1::Embedding& query = views.front();
  const bool verify = scan_context.candidates > 0 && query.has_scan_context();
  place::SearchOptions search;
  search.top_k = static_cast<int>(
      verify ? std::max<uint32_t>(top_k, static_cast<uint32_t>(scan_context.candidates)) : top_k);
  search.num_candidates = std::max(num_candidates, search.top_k);
  search.rerank = rank_by;
  auto merged = SearchViews(*route.index, views, search);
  if (!merged.ok()) return merged.status();
  if (verify) {
    if (absl::Status s = RerankWithScanContext(*route.index, query.scan_context(), scan_context,
                                               rank_by, &*merged);
        !s.ok()) {
      return s;
    }
    if (merged->size() > top_k) merged->resize(top_k);
  }

  v1::LocalizeResponse response;
  response.set_route_id(route.info.route_id());
  response.set_query_timestamp_us(query.timestamp_us());
  response.set_model_id(route.info.model_id());
  const std::vector<float> variance(query.variance().begin(), query.variance().end());
  const double uncertainty = MeanVariance(variance);
  response.set_query_uncertainty(uncertainty);
  for (size_t r = 0; r < merged->size(); ++r) {
    const place::Candidate& c = (*merged)[r].candidate;
    v1::Candidate* out = response.add_candidates();
    out->set_rank(static_cast<uint32_t>(r));
    out->set_place_index(static_cast<uint64_t>(c.place_id));
    out->set_run_name(c.run);
    out->set_timestamp_us(c.timestamp_us);
    out->mutable_pose()->set_x_m(c.pose.x);
    out->mutable_pose()->set_y_m(c.pose.y);
    out->mutable_pose()->set_yaw_rad(c.pose.yaw);
    out->set_kl_divergence(c.kl);
    out->set_cosine_distance(c.cosine_distance);
    out->set_query_quarter_turns((*merged)[r].quarter_turns);
    out->set_query_lateral_offset_m((*merged)[r].lateral_offset_m);
    if (const auto& sc = (*merged)[r].scan_context_distance) {
      out->set_scan_context_distance(*sc);
      out->set_scan_context_compared(true);
    }
  }

  const v1::AcceptanceThresholds& own = route.info.thresholds();
  const double max_kl = own.max_kl() > 0 ? own.max_kl() : defaults.max_kl;
  const double max_uncertainty =
      own.max_uncertainty() > 0 ? own.max_uncertainty() : defaults.max_uncertainty;
  response.mutable_thresholds()->set_max_kl(max_kl);
  response.mutable_thresholds()->set_max_uncertainty(max_uncertainty);
  std::string reason;
  if (merged->empty()) {
    reason = "route has no places";
  } else if (max_kl > 0 && merged->front().candidate.kl > max_kl) {
    reason = absl::StrFormat("kl %.4g > max_kl %.4g", merged->front().candidate.kl, max_kl);
  } else if (max_uncertainty > 0 && uncertainty > max_uncertainty) {
    reason = absl::StrFormat("uncertainty %.4g > max_uncertainty %.4g", uncertainty, max_uncertainty);
  }
  response.set_accepted(reason.empty());
  response.set_reason(reason);
  return response;
}

}  // namespace radarplace::server
