// Bearer-token authentication with two roles, checked on every call.
//
// Tokens file: one "<token> <role> [name]" per line; '#' starts a comment; blank lines
// are ignored. Roles: "vehicle" (embed, localize, read routes) and "operator" (all of
// that plus upload and delete). Clients send "authorization: Bearer <token>" metadata.
//
// Thread-safe: immutable after Load.
#pragma once

#include <string>
#include <unordered_map>

#include <grpcpp/server_context.h>

#include "absl/status/statusor.h"

namespace radarplace::server {

enum class Role { kVehicle = 0, kOperator = 1 };
const char* RoleName(Role role);

class TokenTable {
 public:
  // A table that admits every caller (no tokens file: loopback development).
  TokenTable() = default;
  // Parses a tokens file; errors name the file, line and problem.
  static absl::StatusOr<TokenTable> Load(const std::string& path);
  static absl::StatusOr<TokenTable> Parse(const std::string& text, const std::string& origin);

  bool enabled() const { return enabled_; }
  size_t size() const { return tokens_.size(); }

  // OK when the call carries a token whose role is at least `needed`;
  // UNAUTHENTICATED without a (known) token, PERMISSION_DENIED with too small a role.
  // `what` names the operation in the message.
  grpc::Status Check(const grpc::ServerContext& context, Role needed,
                     const char* what) const;

 private:
  struct Entry {
    Role role;
    std::string name;
  };
  bool enabled_ = false;
  std::unordered_map<std::string, Entry> tokens_;
};

}  // namespace radarplace::server
