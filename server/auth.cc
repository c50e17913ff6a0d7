#include "server/auth.h"

#include <fstream>
#include <functional>
#include <sstream>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"

namespace radarplace::server {

const char* RoleName(Role role) { return role == Role::kOperator ? "operator" : "vehicle"; }

namespace {

absl::StatusOr<std::string> ReadTable(const std::string& path, const char* what) {
  std::ifstream in(path);
  if (!in) return absl::NotFoundError(absl::StrCat(what, " ", path, ": cannot open"));
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

absl::StatusOr<Role> ParseRole(absl::string_view field, const std::string& where) {
  if (field == "vehicle") return Role::kVehicle;
  if (field == "operator") return Role::kOperator;
  return absl::InvalidArgumentError(
      absl::StrCat(where, "role must be vehicle or operator, got \"", field, "\""));
}

// Calls `row` with the whitespace-separated fields of every line that has any ('#'
// starts a comment), stopping at the first error.
absl::Status ForEachRow(
    const std::string& text,
    const std::function<absl::Status(int line_number, const std::vector<absl::string_view>&)>& row) {
  int line_number = 0;
  for (absl::string_view line : absl::StrSplit(text, '\n')) {
    ++line_number;
    if (size_t hash = line.find('#'); hash != absl::string_view::npos) line = line.substr(0, hash);
    std::vector<absl::string_view> fields =
        absl::StrSplit(line, absl::ByAnyChar(" \t\r"), absl::SkipEmpty());
    if (fields.empty()) continue;
    if (absl::Status s = row(line_number, fields); !s.ok()) return s;
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<TokenTable> TokenTable::Load(const std::string& path) {
  auto text = ReadTable(path, "tokens file");
  if (!text.ok()) return text.status();
  return Parse(*text, path);
}

absl::Status TokenTable::LoadCertificateRoles(const std::string& path) {
  auto text = ReadTable(path, "certificate roles file");
  if (!text.ok()) return text.status();
  return ParseCertificateRoles(*text, path);
}

absl::Status TokenTable::ParseCertificateRoles(const std::string& text, const std::string& origin) {
  absl::Status parsed = ForEachRow(text, [&](int line_number,
                                             const std::vector<absl::string_view>& fields) {
    const std::string where =
        absl::StrCat("certificate roles file ", origin, " line ", line_number, ": ");
    if (fields.size() != 2) {
      return absl::InvalidArgumentError(absl::StrCat(
          where, "expected \"<certificate common name> <role>\", got ", fields.size(), " fields"));
    }
    auto role = ParseRole(fields[1], where);
    if (!role.ok()) return role.status();
    if (!certificates_.emplace(std::string(fields[0]), Entry{*role, std::string(fields[0])}).second) {
      return absl::InvalidArgumentError(absl::StrCat(where, "duplicate common name"));
    }
    return absl::OkStatus();
  });
  if (!parsed.ok()) return parsed;
  if (certificates_.empty()) {
    return absl::InvalidArgumentError(absl::StrCat("certificate roles file ", origin, ": no entries"));
  }
  enabled_ = true;
  return absl::OkStatus();
}

grpc::Status TokenTable::Admit(const Entry& entry, const char* kind, Role needed,
                               const char* what) {
  if (static_cast<int>(entry.role) >= static_cast<int>(needed)) return grpc::Status::OK;
  return grpc::Status(grpc::StatusCode::PERMISSION_DENIED,
                      absl::StrCat(what, " needs role ", RoleName(needed), "; ", kind, " \"",
                                   entry.name, "\" has role ", RoleName(entry.role)));
}

absl::StatusOr<TokenTable> TokenTable::Parse(const std::string& text, const std::string& origin) {
  TokenTable table;
  table.enabled_ = true;
  absl::Status parsed = ForEachRow(text, [&](int line_number,
                                             const std::vector<absl::string_view>& fields) {
    const std::string where = absl::StrCat("tokens file ", origin, " line ", line_number, ": ");
    if (fields.size() < 2 || fields.size() > 3) {
      return absl::InvalidArgumentError(
          absl::StrCat(where, "expected \"<token> <role> [name]\", got ", fields.size(), " fields"));
    }
    auto role = ParseRole(fields[1], where);
    if (!role.ok()) return role.status();
    if (fields[0].size() < 8) {
      return absl::InvalidArgumentError(absl::StrCat(where, "token shorter than 8 characters"));
    }
    std::string name = fields.size() == 3 ? std::string(fields[2]) : absl::StrCat("line", line_number);
    if (!table.tokens_.emplace(std::string(fields[0]), Entry{*role, name}).second) {
      return absl::InvalidArgumentError(absl::StrCat(where, "duplicate token"));
    }
    return absl::OkStatus();
  });
  if (!parsed.ok()) return parsed;
  if (table.tokens_.empty()) {
    return absl::InvalidArgumentError(absl::StrCat("tokens file ", origin, ": no tokens"));
  }
  return table;
}

grpc::Status TokenTable::Check(const grpc::ServerContext& context, Role needed,
                               const char* what) const {
  if (!enabled_) return grpc::Status::OK;
  if (!certificates_.empty()) {
    // gRPC reports a client certificate's subject only once it has verified it against
    // the client CA.
    std::shared_ptr<const grpc::AuthContext> auth = context.auth_context();
    if (auth != nullptr && auth->IsPeerAuthenticated()) {
      for (const grpc::string_ref& name : auth->FindPropertyValues("x509_common_name")) {
        auto it = certificates_.find(std::string(name.data(), name.size()));
        if (it != certificates_.end()) return Admit(it->second, "certificate", needed, what);
      }
    }
  }
  const auto& metadata = context.client_metadata();
  auto it = metadata.find("authorization");
  if (it == metadata.end()) {
    return grpc::Status(grpc::StatusCode::UNAUTHENTICATED,
                        "missing \"authorization: Bearer <token>\" metadata");
  }
  absl::string_view value(it->second.data(), it->second.size());
  constexpr absl::string_view kBearer = "Bearer ";
  if (!absl::StartsWithIgnoreCase(value, kBearer)) {
    return grpc::Status(grpc::StatusCode::UNAUTHENTICATED,
                        "authorization metadata must be \"Bearer <token>\"");
  }
  std::string token(absl::StripAsciiWhitespace(value.substr(kBearer.size())));
  auto entry = tokens_.find(token);
  if (entry == tokens_.end()) {
    return grpc::Status(grpc::StatusCode::UNAUTHENTICATED, "unknown bearer token");
  }
  return Admit(entry->second, "token", needed, what);
}

}  // namespace radarplace::server
