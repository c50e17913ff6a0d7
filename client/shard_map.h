// Which map shards own a route.
//
// A route lives on `replication` map shards (1 by default: one shard). The owners are
// chosen by rendezvous (highest-random-weight) hashing of the route id over the shard
// list: every client computes the same owners from the same list with no
// coordination, and adding or removing a shard moves only the routes that land on or
// leave that shard (about R/N of them), unlike `hash mod N`. The first owner is the
// primary. A placement file pins routes explicitly and wins over the hash:
//
//   # route_id   shard target(s), each one of the shards; several = replicas
//   city-loop    map-0.map:50051
//   harbour      map-2.map:50051 map-0.map:50051
//
// Targets are compared as strings: every client must name the shards the same way.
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
  // `shards` must be non-empty and distinct; 1 <= replication <= shards.size().
  static absl::StatusOr<ShardMap> Create(std::vector<std::string> shards, int replication = 1);
  // As Create, plus pins from a placement file (format above). Errors name the file,
  // line, and the unknown shard or duplicated route.
  static absl::StatusOr<ShardMap> CreateWithPlacement(std::vector<std::string> shards,
                                                      const std::string& placement_path,
                                                      int replication = 1);
  // Parses placement text; `what` names its source in errors.
  static absl::StatusOr<ShardMap> CreateWithPlacementText(std::vector<std::string> shards,
                                                          const std::string& text,
                                                          const std::string& what,
                                                          int replication = 1);

  const std::vector<std::string>& shards() const { return shards_; }
  int replication() const { return replication_; }
  // Indices into shards() of the route's owners, primary first (pinned: as listed).
  std::vector<size_t> OwnerIndices(const std::string& route_id) const;
  // Index into shards() of the route's primary owner.
  size_t OwnerIndex(const std::string& route_id) const { return OwnerIndices(route_id)[0]; }
  const std::string& Owner(const std::string& route_id) const {
    return shards_[OwnerIndex(route_id)];
  }
  bool IsPinned(const std::string& route_id) const { return pins_.count(route_id) > 0; }

 private:
  ShardMap(std::vector<std::string> shards, int replication)
      : shards_(std::move(shards)), replication_(replication) {}
  std::vector<std::string> shards_;
  int replication_ = 1;
  std::map<std::string, std::vector<size_t>> pins_;
};

}  // namespace radarplace::client
