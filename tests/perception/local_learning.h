#pragma once

// Test and benchmark helper: the learning period (LearnPerception) over a pong::world rendered
// in-process behind the agent's PixelWorld port (tests may use the world; the agent may not).

#include <memory>

#include "agent/core/action.h"
#include "agent/perception/learned_perceiver.h"
#include "agent/perception/learning_period.h"
#include "agent/perception/perception_config.h"
#include "server/world/world.h"

namespace bootstrap::perception::test_support {

struct LocalLearning {
  pong::world::World world;                     // as the learning period left it
  std::unique_ptr<LearnedPerceiver> perceiver;  // nullptr when learning failed
};

// Creates a world from `world_config` and `seed`, babbles through the learning period with an
// Rng derived from `seed` and returns the learned perceiver.
LocalLearning LearnLocally(const pong::world::WorldConfig& world_config, uint64_t seed,
                           const PerceptionConfig& config = {});

// The same with the world's seed and the babbling's seed given apart (an experiment's trial:
// world_seed, and DeriveSeed(agent_seed, "perception") for the babbling).
LocalLearning LearnLocally(const pong::world::WorldConfig& world_config, uint64_t world_seed,
                           uint64_t babble_seed, const PerceptionConfig& config);

// The learning period itself, run to its end over an in-process world with the two seeds as
// above, for tests that look inside it (the background votes, the trackers).
struct LocalPeriod {
  pong::world::World world;
  std::unique_ptr<LearningPeriod> period;  // phase kDone
};
LocalPeriod RunLearningPeriodLocally(const pong::world::WorldConfig& world_config,
                                     uint64_t world_seed, uint64_t babble_seed,
                                     const PerceptionConfig& config);

}  // namespace bootstrap::perception::test_support
