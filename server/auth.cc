#include "server/auth.h"

#include <fstream>
#include <sstream>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"

namespace radarplace::server {

const char* RoleName(Role role) { return role == Role::kOperator ? "operator" : "vehicle"; }

absl::StatusOr<TokenTable> TokenTable::Load(const std::string& path) {
  std::ifstream in(path);
  if (!in) return absl::NotFoundError(absl::StrCat("tokens file ", path, ": cannot open"));
  std::stringstream text;
  text << in.rdbuf();
  return Parse(text.str(), path);
}

absl::StatusOr<TokenTable> TokenTable::Parse(const std::string& text, const std::string& origin) {
  TokenTable table;
  table.enabled_ = true;
  int line_number = 0;
  for (absl::string_view line : absl::StrSplit(text, '\n')) {
    ++line_number;
    if (size_t hash = line.find('#'); hash != absl::string_view::npos) line = line.substr(0, hash);
    std::vector<absl::string_view> fields =
        absl::StrSplit(line, absl::ByAnyChar(" \t\r"), absl::SkipEmpty());
    if (fields.empty()) continue;
    auto where = [&] { return absl::StrCat("tokens file ", origin, " line ", line_number, ": "); };
    if (fields.size() < 2 || fields.size() > 3) {
      return absl::InvalidArgumentError(
          absl::StrCat(where(), "expected \"<token> <role> [name]\", got ", fields.size(), " fields"));
    }
    Role role;
    if (fields[1] == "vehicle") {
      role = Role::kVehicle;
    } else if (fields[1] == "operator") {
      role = Role::kOperator;
    } else {
      return absl::InvalidArgumentError(
          absl::StrCat(where(), "role must be vehicle or operator, got \"", fields[1], "\""));
    }
    if (fields[0].size() < 8) {
      return absl::InvalidArgumentError(absl::StrCat(where(), "token shorter than 8 characters"));
    }
    std::string name = fields.size() == 3 ? std::string(fields[2]) : absl::StrCat("line", line_number);
    if (!table.tokens_.emplace(std::string(fields[0]), Entry{role, name}).second) {
      return absl::InvalidArgumentError(absl::StrCat(where(), "duplicate token"));
    }
  }
  if (table.tokens_.empty()) {
    return absl::InvalidArgumentError(absl::StrCat("tokens file ", origin, ": no tokens"));
  }
  return table;
}

grpc::Status TokenTable::Check(const grpc::ServerContext& context, Role needed,
                               const char* what) const {
  if (!enabled_) return grpc::Status::OK;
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
  if (static_cast<int>(entry->second.role) < static_cast<int>(needed)) {
    return grpc::Status(grpc::StatusCode::PERMISSION_DENIED,
                        absl::StrCat(what, " needs role ", RoleName(needed), "; token \"",
                                     entry->second.name, "\" has role ",
                                     RoleName(entry->second.role)));
  }
  return grpc::Status::OK;
}

}  // namespace radarplace::server
