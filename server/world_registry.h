#pragma once

// WorldRegistry: what is global across a WorldService's shards. It hands out world ids
// (WorldIds), holds the server's world limit and memory budget and each client's quotas
// (ServiceOptions::max_worlds, max_world_memory_bytes, max_client_worlds,
// max_client_world_memory_bytes), and places a new world in a shard: the one where its client
// has the fewest worlds, then the one with the fewest worlds, so one client's worlds spread
// evenly and its first world lands in shard 0; or, placing by client, the shard where its
// client has worlds, else the one with the fewest worlds.
//
// Thread-safe: every method takes the registry's own lock, so the limits and quotas hold
// exactly whatever the threads. Lock order: a shard's lock, then the registry's.

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "common/mutex.h"
#include "server/service_error.h"
#include "server/world_ids.h"

namespace pong::server {

// A world's limits as the registry holds them (from ServiceOptions).
struct RegistryLimits {
  uint32_t max_worlds = 0;
  uint64_t max_world_memory_bytes = 0;
  uint32_t max_client_worlds = 0;
  uint64_t max_client_world_memory_bytes = 0;
  bool place_by_client = false;  // ServiceOptions::place_by_client
};

// Where an admitted world goes: its id (in `shard`, i.e. id % shards == shard) and the number
// of worlds open with it.
struct Placement {
  uint64_t id = 0;
  int shard = 0;
  size_t open_worlds = 0;
};

// The memory counted against the server's budget and against one client's quota.
struct MemoryUse {
  uint64_t server_bytes = 0;
  uint64_t client_bytes = 0;
};

class WorldRegistry {
 public:
  WorldRegistry(const RegistryLimits& limits, int shards);

  // Admits a new world of `client` that holds `memory_bytes` (WorldMemoryBytes of a `width` x
  // `height` frame, named in the messages): RESOURCE_EXHAUSTED when the server's world limit
  // or memory budget, or the client's world quota or memory quota, would be exceeded.
  // Otherwise counts the world and returns its id and shard.
  ServiceResult<Placement> Admit(const std::string& client, uint64_t memory_bytes, int width,
                                 int height) EXCLUDES(mutex_);
  // Releases what Admit counted for a world of `client` in `shard` holding `memory_bytes`.
  void Release(const std::string& client, int shard, uint64_t memory_bytes) EXCLUDES(mutex_);

  size_t open_worlds() const EXCLUDES(mutex_);
  // The memory of the open worlds, all of them and `client`'s.
  MemoryUse memory(const std::string& client) const EXCLUDES(mutex_);

 private:
  // What one client's open worlds hold, and how many are in each shard.
  struct ClientUsage {
    uint32_t worlds = 0;
    uint64_t memory_bytes = 0;
    std::vector<uint32_t> shard_worlds;
  };
  // The shard a new world of `client` goes to.
  int Place(const std::string& client) const REQUIRES(mutex_);

  const RegistryLimits limits_;
  mutable p2p::Mutex mutex_;
  WorldIds ids_ GUARDED_BY(mutex_);
  size_t open_worlds_ GUARDED_BY(mutex_) = 0;
  uint64_t memory_bytes_ GUARDED_BY(mutex_) = 0;           // WorldMemoryBytes over the open worlds
  std::vector<uint32_t> shard_worlds_ GUARDED_BY(mutex_);  // open worlds per shard
  // Keyed by Caller::client; only clients with open worlds have an entry.
  std::map<std::string, ClientUsage> usage_ GUARDED_BY(mutex_);
};

}  // namespace pong::server
