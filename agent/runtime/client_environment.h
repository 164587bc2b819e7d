#pragma once

// ClientEnvironment: a learning::Environment over one world of a pong-server, seen through
// the agent's perception. Reset and Step go through the client (lock-step); every frame is
// given to the Perceiver, whose surface values are what the agent sees. No ground truth.
//
// Borrows the client and the perceiver (they must outlive it). The step path decodes into a
// reused Observation and allocates nothing. Not thread-safe.

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "agent/core/perceiver.h"
#include "agent/learning/environment.h"
#include "client/client.h"

namespace bootstrap::runtime {

class ClientEnvironment final : public learning::Environment {
 public:
  // `perceiver` may be null: then there are no surface variables (the random agent).
  ClientEnvironment(pong::client::Client& client, uint64_t world_id, Perceiver* perceiver);

  const std::vector<std::string>& surface_variable_names() const override;
  p2p::Status Reset(std::optional<uint64_t> seed) override;
  p2p::Status Step(Action action) override;
  std::span<const double> surface_values() const override;
  double reward() const override { return observation_.reward; }
  learning::EpisodeEnd end() const override;

 private:
  pong::client::Client& client_;
  uint64_t world_id_;
  Perceiver* perceiver_;
  pong::client::Observation observation_;
  std::vector<std::string> no_names_;
};

// The wire action of a learning action (the same index order).
pong::client::Action ToClientAction(Action action);

}  // namespace bootstrap::runtime
