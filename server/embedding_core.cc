#include "server/embedding_core.h"

#include "absl/strings/str_cat.h"
#include "lib/radar/polar_scan.h"
#include "lib/radar/query_views.h"
#include "server/scan_context_descriptor.h"

namespace radarplace::server {

v1::ModelInfo ToProto(const model::ModelInfo& info, int bins_needed_oxford) {
  v1::ModelInfo out;
  out.set_model_id(info.model_id);
  out.set_backbone(info.backbone);
  out.set_width(info.width);
  out.set_metres_per_pixel(info.metres_per_pixel);
  out.set_dim(info.dim);
  out.set_default_samples(info.default_samples);
  out.set_dropout(info.dropout);
  out.set_strategy(info.strategy);
  out.set_bins_needed_oxford(bins_needed_oxford);
  out.set_query_headings(info.query_headings);
  out.set_query_lateral_search_m(info.query_lateral_m);
  out.set_families(info.families);
  return out;
}

EmbeddingCore::EmbeddingCore(std::shared_ptr<model::Embedder> embedder,
                             const BatchingOptions& batching, int max_scans_per_request,
                             ServerMetrics* metrics, int64_t max_message_bytes)
    : embedder_(std::move(embedder)),
      decoder_(embedder_->info().width, embedder_->info().metres_per_pixel),
      max_scans_per_request_(max_scans_per_request),
      batcher_(std::make_unique<EmbedBatcher>(embedder_, batching, metrics)) {
  info_ = ToProto(embedder_->info(), decoder_.BinsNeeded(radar::kOxfordRangeResolutionM));
  scan_context_ = baseline::ServiceScanContextOptions(embedder_->info().width,
                                                      embedder_->info().metres_per_pixel);
  info_.set_max_scans_per_request(static_cast<uint32_t>(std::max(0, max_scans_per_request)));
  info_.set_max_message_bytes(static_cast<uint64_t>(std::max<int64_t>(0, max_message_bytes)));
}

absl::StatusOr<v1::EmbedResponse> EmbeddingCore::Embed(const v1::EmbedRequest& request,
                                                       absl::Time deadline) const {
  const int n = request.scans_size();
  if (n == 0) return absl::InvalidArgumentError("scans: empty (send 1 or more)");
  if (n > max_scans_per_request_) {
    return absl::InvalidArgumentError(
        absl::StrCat("scans: at most ", max_scans_per_request_, " per request, got ", n));
  }
  if (request.samples() > kMaxSamples) {
    return absl::InvalidArgumentError(
        absl::StrCat("samples: expected 0..", kMaxSamples, ", got ", request.samples()));
  }
  if (request.headings() != 0 && !model::ValidQueryHeadings(static_cast<int>(request.headings()))) {
    return absl::InvalidArgumentError(
        absl::StrCat("headings: expected 0, 1, 2 or 4, got ", request.headings()));
  }
  radar::QuerySearch search;
  search.headings = request.headings() == 0 ? 1 : static_cast<int>(request.headings());
  search.lateral_m = request.lateral_search_m();
  const int w = decoder_.width();
  const double mpp = embedder_->info().metres_per_pixel;
  if (absl::Status s = radar::ValidateQuerySearch(search, w, mpp, "lateral_search_m"); !s.ok()) {
    return s;
  }
  const std::vector<radar::QueryView> views = radar::QueryViews(search, mpp);
  const int v_count = static_cast<int>(views.size());
  const size_t pixels = static_cast<size_t>(w) * w;
  std::vector<float> images(pixels * n * v_count);
  for (int i = 0; i < n; ++i) {
    float* as_driven = images.data() + pixels * i * v_count;
    absl::Status s = decoder_.Decode(request.scans(i), absl::StrCat("scans[", i, "]"), as_driven);
    if (!s.ok()) return s;
    if (request.scans(i).cartesian().has_scan_context()) {
      s = CheckScanContext(request.scans(i).cartesian().scan_context(),
                           absl::StrCat("scans[", i, "].cartesian.scan_context"));
      if (!s.ok()) return s;
    }
    radar::RenderQueryViews(as_driven, w, views, as_driven);
  }
  model::EmbedOptions options;
  options.samples = static_cast<int>(request.samples());
  options.deterministic_only = request.deterministic_only();
  auto families = batcher_->Embed(std::move(images), n * v_count, options, deadline);
  if (!families.ok()) return families.status();
  v1::EmbedResponse response;
  for (int k = 0; k < n * v_count; ++k) {
    const int i = k / v_count;
    const radar::QueryView& view = views[k % v_count];
    model::EmbeddingFamily& family = (*families)[k];
    v1::Embedding* e = response.add_embeddings();
    e->set_model_id(info_.model_id());
    e->set_samples(family.samples);
    e->mutable_mean()->Assign(family.mean.begin(), family.mean.end());
    e->mutable_variance()->Assign(family.variance.begin(), family.variance.end());
    e->mutable_deterministic()->Assign(family.deterministic.begin(), family.deterministic.end());
    e->set_timestamp_us(ScanDecoder::Timestamp(request.scans(i)));
    e->set_quarter_turns(static_cast<uint32_t>(view.quarter_turns));
    e->set_lateral_offset_m(view.lateral_offset_m);
    if (k % v_count == 0) {
      // The descriptor goes on the as-driven family: made from a polar scan whose shape
      // Decode accepted (one too coarse for it, under 120 azimuths or 40 bins in range,
      // goes without and is then not re-ranked), or passed on from an image.
      const v1::Scan& scan = request.scans(i);
      if (scan.has_polar()) {
        auto sc = DescribePolarScan(scan.polar(), scan_context_);
        if (sc.ok()) *e->mutable_scan_context() = std::move(*sc);
      } else if (scan.cartesian().has_scan_context()) {
        *e->mutable_scan_context() = scan.cartesian().scan_context();
      }
    }
  }
  return response;
}

}  // namespace radarplace::server
