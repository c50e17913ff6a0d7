// Which map shard owns a route.
//
// A route lives on exactly one map shard. By default the owner is chosen by
// rendezvous (highest-random-weight) hashing of the route id over the shard list:
// every client computes the same owner from the same list with no coordination,
// and adding or removing a shard moves only the routes that land on or leave that
// shard (about 1/N of them), unlike `hash mod N`. A placement file pins routes
// explicitly and wins over the hash:
//
//   # route_id   shard target (must be one of the shards)
//   city-loop    map-0.map:50051
//   harbour      map-2.map:50051
//
// Immutable after construction; thread-safe.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"

namespace radarplace::client {

// 64-bit FNV-1a followed by a SplitMix64 finaliser: stable across platforms and
// releases (std::hash is neither), and well mixed for short similar strings.
uint64_t StableHash64(std::string_view text);

class ShardMap {
 public:
  // `shards` must be non-empty and distinct.
  static absl::StatusOr<ShardMap> Create(std::vector<std::string> shards);
  // As Create, plus pins from a placement file (format above). Errors name the file,
  // line, and the unknown shard or duplicated route.
  static absl::StatusOr<ShardMap> CreateWithPlacement(std::vector<std::string> shards,
                                                      const std::string& placement_path);
  // Parses placement text; `what` names its source in errors.
  static absl::StatusOr<ShardMap> CreateWithPlacementText(std::vector<std::string> shards,
                                                          const std::string& text,
                                                          const std::string& what);

  const std::vector<std::string>& shards() const { return shards_; }
  // Index into shards() of the route's owner.
  size_t OwnerIndex(const std::string& route_id) const;
  const std::string& Owner(const std::string& route_id) const {
    return shards_[OwnerIndex(route_id)];
  }
  bool IsPinned(const std::string& route_id) const { return pins_.count(route_id) > 0; }

 private:
  explicit ShardMap(std::vector<std::string> shards) : shards_(std::move(shards)) {}
  std::vector<std::string> shards_;
  std::map<std::string, size_t> pins_;
};

}  // namespace radarplace::client
