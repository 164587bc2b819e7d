#include "tests/perception/local_learning.h"

#include "agent/perception/babbler.h"
#include "agent/perception/perception_learner.h"

namespace bootstrap::perception::testing {

pong::world::Action ToWorld(pong::client::Action a) {
  return static_cast<pong::world::Action>(static_cast<uint8_t>(a));
}

LocalLearning LearnLocally(const pong::world::WorldConfig& world_config, uint64_t seed,
                           const PerceptionConfig& config) {
  pong::world::World world = pong::world::World::Create(world_config, seed).value();
  p2p::Rng rng(p2p::DeriveSeed(seed, "agent"));
  p2p::BitFrame frame;
  world.Reset();
  world.Render(frame);
  PerceptionLearner learner(config, frame.width(), frame.height());
  Babbler babbler(frame.height(), config.hold_min_fraction, config.hold_max_fraction);
  learner.BeginEpisode();
  learner.Observe(frame);
  while (learner.phase() != PerceptionLearner::Phase::kDone) {
    if (world.episode_over()) {
      world.Reset();
      learner.BeginEpisode();
      babbler.BeginEpisode();
    } else {
      const auto actions = learner.phase() == PerceptionLearner::Phase::kBackground
                               ? Babbler::BackgroundActions()
                               : Babbler::TrackingActions();
      world.Step(ToWorld(babbler.Next(actions, rng)));
    }
    world.Render(frame);
    learner.Observe(frame);
  }
  auto perceiver = learner.Finish();
  return {std::move(world), perceiver.ok() ? std::move(perceiver).value() : nullptr};
}

}  // namespace bootstrap::perception::testing
