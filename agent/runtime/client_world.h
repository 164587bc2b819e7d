#pragma once

// ClientWorld: the agent's PixelWorld port over one world of a pong-server, reached through
// the network client. This is the only place where the agent meets the client: everything
// else (the learning period, the episodes, refinement) runs on the port. Reset and Step go
// through a StepChannel (step_channel.h): one round trip each, or one item of a batch that
// steps many trials' worlds at once; the frame is viewed where the client decoded it, not
// copied.
//
// Borrows the channel or the client (it must outlive this). The step path reuses one Observation
// and allocates nothing. Not thread-safe.

#include <cstdint>
#include <optional>

#include "agent/core/pixel_world.h"
#include "agent/runtime/step_channel.h"
#include "pong/client/client.h"

namespace bootstrap::runtime {

class ClientWorld final : public PixelWorld {
 public:
  // World `world_id`, already created on the client behind `channel`.
  ClientWorld(StepChannel& channel, uint64_t world_id);
  // World `world_id` of `client`, lock-step (one round trip per Reset and Step).
  ClientWorld(pong::client::Client& client, uint64_t world_id);
  ClientWorld(const ClientWorld&) = delete;
  ClientWorld& operator=(const ClientWorld&) = delete;

  p2p::Status Reset(std::optional<uint64_t> seed = std::nullopt) override;
  p2p::Status Step(Action action) override;
  p2p::BitFrameView frame() const override { return observation_.frame(); }
  double reward() const override { return observation_.reward; }
  bool terminated() const override { return observation_.terminated; }
  bool truncated() const override { return observation_.truncated; }

  uint64_t world_id() const { return world_id_; }
  // The latest Reset's or Step's observation (the server's episode and step numbers); the
  // reference stays valid, its contents change with each call.
  const pong::client::Observation& observation() const { return observation_; }

 private:
  std::optional<LockStepChannel> lock_step_;  // the channel of the lock-step constructor
  StepChannel& channel_;
  uint64_t world_id_;
  pong::client::Observation observation_;
};

}  // namespace bootstrap::runtime
