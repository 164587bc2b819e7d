#include "agent/runtime/world_channel.h"

#include <fmt/format.h>

namespace bootstrap::runtime {

p2p::Status WorldChannel::Reset(uint64_t world_id, std::optional<uint64_t> seed,
                                pong::client::Observation& out) {
  return Checked(world_id, steps_.Reset(world_id, seed, out));
}

p2p::Status WorldChannel::Step(uint64_t world_id, pong::client::Action action,
                               pong::client::Observation& out) {
  return Checked(world_id, steps_.Step(world_id, action, out));
}

p2p::Status WorldChannel::Checked(uint64_t world_id, p2p::Status status) const {
  if (status.code() != p2p::StatusCode::kNotFound) return status;
  return p2p::Unavailable(
      fmt::format("the server at {} no longer has world {} (restarted, or dropped the world): {}",
                  endpoint_, world_id, status.message()));
}

}  // namespace bootstrap::runtime
