// The embedding work behind EmbeddingService, usable in-process: validates and decodes
// the scans of an EmbedRequest, runs them through the dynamic batcher, and returns
// the families in wire form.
//
// Thread-safe: Embed may be called concurrently.
#pragma once

#include <memory>

#include "absl/status/statusor.h"
#include "absl/time/time.h"
#include "lib/baseline/scan_context.h"
#include "lib/model/embedder.h"
#include "radarplace/v1/embedding.pb.h"
#include "server/embed_batcher.h"
#include "server/scan_decoder.h"
#include "server/server.h"

namespace radarplace::server {

inline constexpr uint32_t kMaxSamples = 256;

class EmbeddingCore {
 public:
  EmbeddingCore(std::shared_ptr<model::Embedder> embedder, const BatchingOptions& batching,
                int max_scans_per_request, ServerMetrics* metrics,
                int64_t max_message_bytes = 0);

  const v1::ModelInfo& info() const { return info_; }
  // INVALID_ARGUMENT naming "scans[i]..." or "samples"; RESOURCE_EXHAUSTED when the
  // batching queue is full; DEADLINE_EXCEEDED past `deadline`.
  absl::StatusOr<v1::EmbedResponse> Embed(const v1::EmbedRequest& request, absl::Time deadline) const;
  const ScanDecoder& decoder() const { return decoder_; }
  EmbedBatcher& batcher() const { return *batcher_; }

 private:
  std::shared_ptr<model::Embedder> embedder_;
  v1::ModelInfo info_;
  ScanDecoder decoder_;
  baseline::ScanContextOptions scan_context_;  // the model's (ServiceScanContextOptions)
  int max_scans_per_request_;
  std::unique_ptr<EmbedBatcher> batcher_;
};

// Wire form of a model's description (bins_needed for the Oxford resolution).
v1::ModelInfo ToProto(const model::ModelInfo& info, int bins_needed_oxford);

}  // namespace radarplace::server
