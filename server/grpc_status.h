// absl::Status inside, grpc::Status at the edge: the codes map one to one.
#pragma once

#include <grpcpp/support/status.h>

#include <cstddef>
#include <string>
#include "absl/strings/string_view.h"

#include "absl/status/status.h"
#include "server/user_string.h"

namespace radarplace::server {

// Longest status message sent to a client: a message travels in HTTP/2 trailers, and
// one over the peer's metadata limit (8 KiB by default) would reach it as
// RESOURCE_EXHAUSTED instead of the real status.
inline constexpr size_t kMaxStatusMessageBytes = 1024;

// Same code, same message (cut to kMaxStatusMessageBytes).
grpc::Status ToGrpcStatus(const absl::Status& status);
absl::Status FromGrpcStatus(const grpc::Status& status);

}  // namespace radarplace::server
