#include "client/shard_map.h"

#include <set>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"
#include "client/connection.h"

namespace radarplace::client {

uint64_t StableHash64(std::string_view text) {
  uint64_t h = 14695981039346656037ull;
  for (unsigned char c : text) {
    h ^= c;
    h *= 1099511628211ull;
  }
  h ^= h >> 30;
  h *= 0xbf58476d1ce4e5b9ull;
  h ^= h >> 27;
  h *= 0x94d049bb133111ebull;
  h ^= h >> 31;
  return h;
}

absl::StatusOr<ShardMap> ShardMap::Create(std::vector<std::string> shards) {
  if (shards.empty()) return absl::InvalidArgumentError("shard list is empty: give at least one target");
  std::set<std::string> seen;
  for (const auto& s : shards) {
    if (s.empty()) return absl::InvalidArgumentError("shard list has an empty target");
    if (!seen.insert(s).second) {
      return absl::InvalidArgumentError(absl::StrCat("shard '", s, "' is listed twice"));
    }
  }
  return ShardMap(std::move(shards));
}

absl::StatusOr<ShardMap> ShardMap::CreateWithPlacement(std::vector<std::string> shards,
                                                       const std::string& placement_path) {
  auto text = ReadSmallFile(placement_path);
  if (!text.ok()) return text.status();
  return CreateWithPlacementText(std::move(shards), *text, placement_path);
}

absl::StatusOr<ShardMap> ShardMap::CreateWithPlacementText(std::vector<std::string> shards,
                                                           const std::string& text,
                                                           const std::string& what) {
  auto map = Create(std::move(shards));
  if (!map.ok()) return map.status();
  int line_number = 0;
  for (absl::string_view line : absl::StrSplit(text, '\n')) {
    ++line_number;
    const size_t hash = line.find('#');
    if (hash != absl::string_view::npos) line = line.substr(0, hash);
    std::vector<absl::string_view> fields =
        absl::StrSplit(line, absl::ByAnyChar(" \t\r"), absl::SkipEmpty());
    if (fields.empty()) continue;
    if (fields.size() != 2) {
      return absl::InvalidArgumentError(absl::StrCat(
          what, ":", line_number, ": expected 'route_id shard_target', got ", fields.size(),
          " fields"));
    }
    const std::string route(fields[0]);
    const std::string target(fields[1]);
    size_t index = map->shards_.size();
    for (size_t i = 0; i < map->shards_.size(); ++i) {
      if (map->shards_[i] == target) index = i;
    }
    if (index == map->shards_.size()) {
      return absl::InvalidArgumentError(absl::StrCat(what, ":", line_number, ": shard '", target,
                                                     "' for route '", route,
                                                     "' is not in the shard list"));
    }
    if (!map->pins_.emplace(route, index).second) {
      return absl::InvalidArgumentError(
          absl::StrCat(what, ":", line_number, ": route '", route, "' is placed twice"));
    }
  }
  return map;
}

size_t ShardMap::OwnerIndex(const std::string& route_id) const {
  auto pin = pins_.find(route_id);
  if (pin != pins_.end()) return pin->second;
  // Rendezvous hashing: the shard with the highest weight h(shard, route) wins.
  size_t best = 0;
  uint64_t best_weight = 0;
  for (size_t i = 0; i < shards_.size(); ++i) {
    const uint64_t weight = StableHash64(absl::StrCat(shards_[i], "\n", route_id));
    if (i == 0 || weight > best_weight) {
      best = i;
      best_weight = weight;
    }
  }
  return best;
}

}  // namespace radarplace::client
