#pragma once

// Test and benchmark helper: the learning period (LearnPerception) over a pong::world rendered
// in-process behind the agent's PixelWorld port (tests may use the world; the agent may not).

#include <memory>

#include "agent/core/action.h"
#include "agent/perception/learned_perceiver.h"
#include "agent/perception/perception_config.h"
#include "server/world/world.h"

namespace bootstrap::perception::testing {

struct LocalLearning {
  pong::world::World world;                     // as the learning period left it
  std::unique_ptr<LearnedPerceiver> perceiver;  // nullptr when learning failed
};

// Creates a world from `world_config` and `seed`, babbles through the learning period with an
// Rng derived from `seed` and returns the learned perceiver.
LocalLearning LearnLocally(const pong::world::WorldConfig& world_config, uint64_t seed,
                           const PerceptionConfig& config = {});

}  // namespace bootstrap::perception::testing
