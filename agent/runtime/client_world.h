#pragma once

// ClientWorld: the agent's PixelWorld port over one world of a pong-server, reached through
// the network client. This is the only place where the agent meets the client: everything
// else (the learning period, the episodes, refinement) runs on the port. Lock-step: Reset and
// Step are one round trip each; the frame is viewed where the client decoded it, not copied.
//
// Borrows the client (it must outlive this). The step path reuses one Observation and
// allocates nothing. Not thread-safe.

#include <cstdint>
#include <optional>

#include "agent/core/pixel_world.h"
#include "client/client.h"

namespace bootstrap::runtime {

class ClientWorld final : public PixelWorld {
 public:
  // World `world_id`, already created on `client`.
  ClientWorld(pong::client::Client& client, uint64_t world_id);

  p2p::Status Reset(std::optional<uint64_t> seed = std::nullopt) override;
  p2p::Status Step(Action action) override;
  p2p::BitFrameView frame() const override { return observation_.frame(); }
  double reward() const override { return observation_.reward; }
  bool terminated() const override { return observation_.terminated; }
  bool truncated() const override { return observation_.truncated; }

  uint64_t world_id() const { return world_id_; }

 private:
  pong::client::Client& client_;
  uint64_t world_id_;
  pong::client::Observation observation_;
};

// The client's wire action for an agent action.
pong::client::Action ToClientAction(Action action);

}  // namespace bootstrap::runtime
