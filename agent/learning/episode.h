#pragma once

// RunEpisode: plays one whole episode of an agent in an environment.

#include <cstdint>
#include <optional>

#include "agent/learning/agent.h"
#include "agent/learning/environment.h"
#include "common/status.h"

namespace bootstrap::learning {

// What one episode achieved.
struct EpisodeStats {
  int hits = 0;               // steps with a positive reward (each paddle hit gives +1)
  int steps = 0;              // actions taken
  double episode_return = 0;  // undiscounted sum of rewards
  bool reached_cap = false;   // the episode was truncated at the step cap
};

// Resets `env` (reseeding it with `seed` when set), then alternates agent and environment
// until the episode ends. The agent learns or not according to agent.learning().
// Environment errors are returned as they are.
p2p::Result<EpisodeStats> RunEpisode(Environment& env, Agent& agent,
                                     std::optional<uint64_t> seed = std::nullopt);

}  // namespace bootstrap::learning
