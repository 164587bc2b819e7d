#pragma once

// RunEpisode: plays one whole episode of an agent in an environment.

#include <cstdint>
#include <optional>

#include "agent/core/episode_record.h"
#include "agent/learning/agent.h"
#include "agent/learning/environment.h"
#include "pong/common/status.h"

namespace bootstrap::learning {

// Resets `env` (reseeding it with `seed` when set), then alternates agent and environment
// until the episode ends. The agent learns or not according to agent.learning().
// Environment errors are returned as they are.
p2p::Result<EpisodeStats> RunEpisode(Environment& env, Agent& agent,
                                     std::optional<uint64_t> seed = std::nullopt);

}  // namespace bootstrap::learning
