#include "server/world_registry.h"

#include <fmt/format.h>

namespace pong::server {

WorldRegistry::WorldRegistry(const RegistryLimits& limits, int shards) : limits_(limits) {
  const p2p::MutexLock lock(mutex_);
  shard_worlds_.assign(static_cast<size_t>(shards), 0);
}

ServiceResult<Placement> WorldRegistry::Admit(const std::string& client, uint64_t memory_bytes,
                                              int width, int height) {
  const p2p::MutexLock lock(mutex_);
  if (open_worlds_ >= limits_.max_worlds) {
    return ServiceError{pong::v1::ERROR_CODE_RESOURCE_EXHAUSTED,
                        fmt::format("this server already hosts {} worlds (its --max-worlds); "
                                    "close some with CloseWorld",
                                    open_worlds_)};
  }
  if (memory_bytes_ + memory_bytes > limits_.max_world_memory_bytes) {
    return ServiceError{
        pong::v1::ERROR_CODE_RESOURCE_EXHAUSTED,
        fmt::format("a {} x {} world in this encoding needs about {} bytes, but the {} open "
                    "worlds already hold {} of this server's {} bytes "
                    "(HandshakeReply.max_world_memory_bytes, pong-server "
                    "--max-world-memory); close worlds with CloseWorld, or use a smaller "
                    "frame or FRAME_ENCODING_PACKED_BITS",
                    width, height, memory_bytes, open_worlds_, memory_bytes_,
                    limits_.max_world_memory_bytes)};
  }
  const auto usage = usage_.find(client);
  const ClientUsage used = usage == usage_.end() ? ClientUsage{} : usage->second;
  if (used.worlds >= limits_.max_client_worlds) {
    return ServiceError{
        pong::v1::ERROR_CODE_RESOURCE_EXHAUSTED,
        fmt::format("this client already has {} worlds open, its quota "
                    "(HandshakeReply.max_client_worlds, pong-server --max-client-worlds); "
                    "close some with CloseWorld",
                    used.worlds)};
  }
  if (used.memory_bytes + memory_bytes > limits_.max_client_world_memory_bytes) {
    return ServiceError{
        pong::v1::ERROR_CODE_RESOURCE_EXHAUSTED,
        fmt::format("a {} x {} world in this encoding needs about {} bytes, but this "
                    "client's {} worlds already hold {} of its quota of {} bytes "
                    "(HandshakeReply.max_client_world_memory_bytes, pong-server "
                    "--max-client-world-memory); close worlds with CloseWorld, or use a "
                    "smaller frame or FRAME_ENCODING_PACKED_BITS",
                    width, height, memory_bytes, used.worlds, used.memory_bytes,
                    limits_.max_client_world_memory_bytes)};
  }
  const int shard = Place(client);
  const auto shards = static_cast<uint64_t>(shard_worlds_.size());
  uint64_t id = ids_.Next();
  // Ids of other shards are skipped, never used.
  while (id % shards != static_cast<uint64_t>(shard)) id = ids_.Next();
  ++open_worlds_;
  memory_bytes_ += memory_bytes;
  ++shard_worlds_[static_cast<size_t>(shard)];
  ClientUsage& owner = usage_[client];
  owner.shard_worlds.resize(shard_worlds_.size());
  ++owner.worlds;
  ++owner.shard_worlds[static_cast<size_t>(shard)];
  owner.memory_bytes += memory_bytes;
  return Placement{id, shard, open_worlds_};
}

void WorldRegistry::Release(const std::string& client, int shard, uint64_t memory_bytes) {
  const p2p::MutexLock lock(mutex_);
  const auto index = static_cast<size_t>(shard);
  --open_worlds_;
  memory_bytes_ -= memory_bytes;
  --shard_worlds_[index];
  auto owner = usage_.find(client);
  if (--owner->second.worlds == 0) {
    usage_.erase(owner);
  } else {
    owner->second.memory_bytes -= memory_bytes;
    --owner->second.shard_worlds[index];
  }
}

size_t WorldRegistry::open_worlds() const {
  const p2p::MutexLock lock(mutex_);
  return open_worlds_;
}

MemoryUse WorldRegistry::memory(const std::string& client) const {
  const p2p::MutexLock lock(mutex_);
  const auto usage = usage_.find(client);
  return {memory_bytes_, usage == usage_.end() ? 0 : usage->second.memory_bytes};
}

int WorldRegistry::Place(const std::string& client) const {
  const auto usage = usage_.find(client);
  const std::vector<uint32_t>* own = usage == usage_.end() ? nullptr : &usage->second.shard_worlds;
  const auto mine = [own](size_t shard) { return own == nullptr ? 0u : (*own)[shard]; };
  size_t best = 0;
  if (limits_.place_by_client) {
    for (size_t i = 0; i < shard_worlds_.size(); ++i) {
      if (mine(i) > 0) return static_cast<int>(i);
      if (shard_worlds_[i] < shard_worlds_[best]) best = i;
    }
    return static_cast<int>(best);
  }
  for (size_t i = 1; i < shard_worlds_.size(); ++i) {
    if (mine(i) < mine(best) || (mine(i) == mine(best) && shard_worlds_[i] < shard_worlds_[best])) {
      best = i;
    }
  }
  return static_cast<int>(best);
}

}  // namespace pong::server
