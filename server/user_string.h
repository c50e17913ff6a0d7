// Quoting strings that came from outside (a route id, a model id, a file's contents) in
// error messages: escaped and cut, so a hostile or corrupt value can neither break a
// log line nor swell a status past what gRPC trailers carry. No gRPC dependency.
#pragma once

#include <cstddef>
#include <string>

#include "absl/strings/string_view.h"

namespace radarplace::server {

// How much of a client-supplied string an error quotes.
inline constexpr size_t kMaxQuotedBytes = 64;

// `value` in double quotes, C-escaped, cut to kMaxQuotedBytes with its full length
// noted: "abc…" (10000 bytes).
std::string QuoteUserString(absl::string_view value);

}  // namespace radarplace::server
