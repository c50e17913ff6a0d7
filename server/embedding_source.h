// Where MapService gets embeddings for raw scans: the in-process EmbeddingCore when one
// binary serves both services, or a remote EmbeddingService (--embedding-target).
//
// Thread-safe: both implementations may be called concurrently.
#pragma once

#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "absl/time/time.h"
#include "radarplace/v1/embedding.pb.h"

namespace radarplace::server {

class EmbeddingCore;

class EmbeddingSource {
 public:
  virtual ~EmbeddingSource() = default;
  // The model behind the embeddings (routes are tied to its model_id).
  virtual absl::StatusOr<v1::ModelInfo> Info() = 0;
  virtual absl::StatusOr<v1::EmbedResponse> Embed(const v1::EmbedRequest& request,
                                                  absl::Time deadline) = 0;
};

std::unique_ptr<EmbeddingSource> MakeLocalEmbeddingSource(const EmbeddingCore* core);

struct RemoteEmbeddingOptions {
  std::string target;        // host:port
  std::string bearer_token;  // sent as "authorization: Bearer ..." when non-empty
  std::string ca_file;       // PEM roots: TLS when set, plaintext otherwise
  int max_message_bytes = 8 << 20;
};
// Connects lazily; Info() is fetched on first use and cached.
absl::StatusOr<std::unique_ptr<EmbeddingSource>> MakeRemoteEmbeddingSource(
    const RemoteEmbeddingOptions& options);

}  // namespace radarplace::server
