#include "client/shard_map.h"

#include <algorithm>
#include <set>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"
#include "client/connection.h"
#include "lib/common/fnv1a.h"

namespace radarplace::client {

uint64_t StableHash64(std::string_view text) {
  uint64_t h = Fnv1a(text.data(), text.size());
  h ^= h >> 30;
  h *= 0xbf58476d1ce4e5b9ull;
  h ^= h >> 27;
  h *= 0x94d049bb133111ebull;
  h ^= h >> 31;
  return h;
}

absl::StatusOr<ShardMap> ShardMap::Create(std::vector<std::string> shards, int replication) {
  if (shards.empty()) return absl::InvalidArgumentError("shard list is empty: give at least one target");
  if (replication < 1 || replication > static_cast<int>(shards.size())) {
    return absl::InvalidArgumentError(absl::StrCat("replication: expected 1..", shards.size(),
                                                   " (the number of shards), got ", replication));
  }
  std::set<std::string> seen;
  for (const auto& s : shards) {
    if (s.empty()) return absl::InvalidArgumentError("shard list has an empty target");
    if (!seen.insert(s).second) {
      return absl::InvalidArgumentError(absl::StrCat("shard '", s, "' is listed twice"));
    }
  }
  return ShardMap(std::move(shards), replication);
}

absl::StatusOr<ShardMap> ShardMap::CreateWithPlacement(std::vector<std::string> shards,
                                                       const std::string& placement_path,
                                                       int replication) {
  auto text = ReadSmallFile(placement_path);
  if (!text.ok()) return text.status();
  return CreateWithPlacementText(std::move(shards), *text, placement_path, replication);
}

absl::StatusOr<ShardMap> ShardMap::CreateWithPlacementText(std::vector<std::string> shards,
                                                           const std::string& text,
                                                           const std::string& what,
                                                           int replication) {
  auto map = Create(std::move(shards), replication);
  if (!map.ok()) return map.status();
  int line_number = 0;
  for (absl::string_view line : absl::StrSplit(text, '\n')) {
    ++line_number;
    const size_t hash = line.find('#');
    if (hash != absl::string_view::npos) line = line.substr(0, hash);
    std::vector<absl::string_view> fields =
        absl::StrSplit(line, absl::ByAnyChar(" \t\r"), absl::SkipEmpty());
    if (fields.empty()) continue;
    if (fields.size() < 2) {
      return absl::InvalidArgumentError(absl::StrCat(
          what, ":", line_number, ": expected 'route_id shard_target [shard_target...]', got ",
          fields.size(), " field"));
    }
    const std::string route(fields[0]);
    std::vector<size_t> owners;
    for (size_t f = 1; f < fields.size(); ++f) {
      const std::string target(fields[f]);
      size_t index = map->shards_.size();
      for (size_t i = 0; i < map->shards_.size(); ++i) {
        if (map->shards_[i] == target) index = i;
      }
      if (index == map->shards_.size()) {
        return absl::InvalidArgumentError(absl::StrCat(what, ":", line_number, ": shard '", target,
                                                       "' for route '", route,
                                                       "' is not in the shard list"));
      }
      for (size_t o : owners) {
        if (o == index) {
          return absl::InvalidArgumentError(absl::StrCat(what, ":", line_number, ": shard '",
                                                         target, "' is listed twice for route '",
                                                         route, "'"));
        }
      }
      owners.push_back(index);
    }
    if (!map->pins_.emplace(route, std::move(owners)).second) {
      return absl::InvalidArgumentError(
          absl::StrCat(what, ":", line_number, ": route '", route, "' is placed twice"));
    }
  }
  return map;
}

std::vector<size_t> ShardMap::OwnerIndices(const std::string& route_id) const {
  auto pin = pins_.find(route_id);
  if (pin != pins_.end()) return pin->second;
  // Rendezvous hashing: the shards with the highest weights h(shard, route) win.
  std::vector<std::pair<uint64_t, size_t>> weights;
  for (size_t i = 0; i < shards_.size(); ++i) {
    weights.emplace_back(StableHash64(absl::StrCat(shards_[i], "\n", route_id)), i);
  }
  std::partial_sort(weights.begin(), weights.begin() + replication_, weights.end(),
                    [](const auto& a, const auto& b) { return a.first > b.first; });
  std::vector<size_t> owners;
  for (int r = 0; r < replication_; ++r) owners.push_back(weights[r].second);
  return owners;
}

}  // namespace radarplace::client
