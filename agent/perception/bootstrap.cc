#include "agent/perception/bootstrap.h"

#include "agent/perception/babbler.h"
#include "agent/perception/perception_learner.h"

namespace bootstrap::perception {

p2p::Result<std::unique_ptr<LearnedPerceiver>> LearnPerceptionModel(
    pong::client::Client& client, uint64_t world_id, p2p::Rng& rng,
    const PerceptionConfig& config) {
  if (p2p::Status s = config.Validate(); !s.ok()) return s;
  p2p::Result<pong::client::Observation> first = client.Reset(world_id);
  if (!first.ok()) return first.status();
  pong::client::Observation obs = std::move(first).value();
  const int width = obs.frame.width();
  const int height = obs.frame.height();

  PerceptionLearner learner(config, width, height);
  Babbler babbler(height, config.hold_min_fraction, config.hold_max_fraction);
  learner.BeginEpisode();
  babbler.BeginEpisode();
  learner.Observe(obs.frame);
  while (learner.phase() != PerceptionLearner::Phase::kDone) {
    if (obs.episode_over()) {
      p2p::Result<pong::client::Observation> reset = client.Reset(world_id);
      if (!reset.ok()) return reset.status();
      obs = std::move(reset).value();
      learner.BeginEpisode();
      babbler.BeginEpisode();
    } else {
      const auto actions = learner.phase() == PerceptionLearner::Phase::kBackground
                               ? Babbler::BackgroundActions()
                               : Babbler::TrackingActions();
      if (p2p::Status s = client.Step(world_id, babbler.Next(actions, rng), obs); !s.ok()) {
        return s;
      }
    }
    if (obs.frame.width() != width || obs.frame.height() != height) {
      return p2p::InvalidArgument("the world's frame size changed during the learning period");
    }
    learner.Observe(obs.frame);
  }
  return learner.Finish();
}

p2p::Result<std::unique_ptr<Perceiver>> LearnPerception(pong::client::Client& client,
                                                        uint64_t world_id, p2p::Rng& rng,
                                                        const PerceptionConfig& config) {
  p2p::Result<std::unique_ptr<LearnedPerceiver>> learned =
      LearnPerceptionModel(client, world_id, rng, config);
  if (!learned.ok()) return learned.status();
  return std::unique_ptr<Perceiver>(std::move(learned).value());
}

}  // namespace bootstrap::perception
