#include "server/route_files.h"

#include <google/protobuf/util/json_util.h>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "server/route_store_layout.h"
#include "server/user_string.h"

namespace radarplace::server {

absl::StatusOr<std::string> ParseCurrent(absl::string_view contents, const std::string& path) {
  const std::string name(absl::StripAsciiWhitespace(contents));
  if (!route_layout::IsVersionDirName(name)) {
    return absl::DataLossError(absl::StrCat(
        path, ": expected the name of a version folder of this route (like v00000001), got ",
        QuoteUserString(name)));
  }
  return name;
}

absl::StatusOr<v1::RouteInfo> ParseManifest(absl::string_view json, const std::string& route_id,
                                            const std::string& path) {
  v1::RouteInfo info;
  auto parsed = google::protobuf::util::JsonStringToMessage(
      google::protobuf::StringPiece(json.data(), json.size()), &info);
  if (!parsed.ok()) {
    std::string why = parsed.ToString();
    if (why.size() > 200) why = why.substr(0, 200) + "...";
    return absl::DataLossError(absl::StrCat(path, ": not a RouteInfo manifest: ", why));
  }
  if (info.route_id() != route_id) {
    return absl::DataLossError(absl::StrCat(path, ": route_id ", QuoteUserString(info.route_id()),
                                            " does not match its folder ",
                                            QuoteUserString(route_id)));
  }
  return info;
}

absl::Status CheckIndexChecksum(const v1::RouteInfo& info, absl::string_view index_bytes,
                                const std::string& index_path) {
  if (info.index_checksum().empty()) return absl::OkStatus();
  const std::string actual = route_layout::IndexChecksum(index_bytes);
  if (actual == info.index_checksum()) return absl::OkStatus();
  return absl::DataLossError(absl::StrCat(index_path, ": checksum ", actual,
                                          ", the manifest records ",
                                          QuoteUserString(info.index_checksum())));
}

}  // namespace radarplace::server
