#include "agent/runtime/client_world.h"

namespace bootstrap::runtime {

ClientWorld::ClientWorld(StepChannel& channel, uint64_t world_id)
    : channel_(channel), world_id_(world_id) {}

ClientWorld::ClientWorld(pong::client::Client& client, uint64_t world_id)
    : lock_step_(std::in_place, client), channel_(*lock_step_), world_id_(world_id) {}

p2p::Status ClientWorld::Reset(std::optional<uint64_t> seed) {
  return channel_.Reset(world_id_, seed, observation_);
}

p2p::Status ClientWorld::Step(Action action) {
  return channel_.Step(world_id_, action, observation_);
}

}  // namespace bootstrap::runtime
