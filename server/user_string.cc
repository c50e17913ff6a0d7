#include "server/user_string.h"

#include "absl/strings/escaping.h"
#include "absl/strings/str_cat.h"

namespace radarplace::server {

std::string QuoteUserString(absl::string_view value) {
  if (value.size() <= kMaxQuotedBytes) return absl::StrCat("\"", absl::CEscape(value), "\"");
  return absl::StrCat("\"", absl::CEscape(value.substr(0, kMaxQuotedBytes)), "...\" (",
                      value.size(), " bytes)");
}

}  // namespace radarplace::server
