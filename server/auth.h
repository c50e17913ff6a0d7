// Authentication with two roles, checked on every call: bearer tokens, and (with TLS and
// a client CA) client certificates, for fleets that issue each vehicle a certificate.
//
// Tokens file: one "<token> <role> [name]" per line; '#' starts a comment; blank lines
// are ignored. Roles: "vehicle" (embed, localize, read routes) and "operator" (all of
// that plus upload and delete). Clients send "authorization: Bearer <token>" metadata.
// Certificate roles file: one "<certificate common name> <role>" per line, same rules.
// A call whose verified client certificate's common name is listed gets that role and
// needs no token; any other call is judged by its token.
//
// Thread-safe: immutable after Load.
#pragma once

#include <string>
#include <unordered_map>

#include <grpcpp/security/auth_context.h>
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

  // Adds the certificate identities of a certificate roles file (enabling the table).
  absl::Status LoadCertificateRoles(const std::string& path);
  absl::Status ParseCertificateRoles(const std::string& text, const std::string& origin);

  bool enabled() const { return enabled_; }
  size_t size() const { return tokens_.size(); }
  size_t certificate_identities() const { return certificates_.size(); }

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
  // OK when `entry`'s role covers `needed`; PERMISSION_DENIED naming the caller (`kind`
  // "token" or "certificate") otherwise.
  static grpc::Status Admit(const Entry& entry, const char* kind, Role needed, const char* what);

  bool enabled_ = false;
  std::unordered_map<std::string, Entry> tokens_;
  std::unordered_map<std::string, Entry> certificates_;  // common name → role
};

}  // namespace radarplace::server
