#pragma once

// WorldChannel: the channel to a world this process created and has not closed (a trial's, a
// probe's): a kNotFound for it means the server forgot it (it restarted, or dropped the
// world), so it becomes a loss of the server, kUnavailable (LostServer, trial.h), and the
// step that owned the world runs again from its seeds.
//
// Borrows the channel and the endpoint (they must outlive it). Not thread-safe.

#include <cstdint>
#include <optional>
#include <string>

#include "agent/runtime/step_channel.h"

namespace bootstrap::runtime {

class WorldChannel final : public StepChannel {
 public:
  // Calls go to `steps`, a channel of the server at `endpoint` (named in the loss).
  WorldChannel(StepChannel& steps, const std::string& endpoint)
      : steps_(steps), endpoint_(endpoint) {}

  p2p::Status Reset(uint64_t world_id, std::optional<uint64_t> seed,
                    pong::client::Observation& out) override;
  p2p::Status Step(uint64_t world_id, pong::client::Action action,
                   pong::client::Observation& out) override;

 private:
  p2p::Status Checked(uint64_t world_id, p2p::Status status) const;

  StepChannel& steps_;
  const std::string& endpoint_;
};

}  // namespace bootstrap::runtime
