#include "agent/perception/bootstrap.h"

#include "agent/perception/babbler.h"
#include "agent/perception/perception_learner.h"

namespace bootstrap::perception {

namespace {

// A pong-server world through the client.
class ClientWorld final : public BabblingWorld {
 public:
  ClientWorld(pong::client::Client& client, uint64_t world_id)
      : client_(client), world_id_(world_id) {}

  p2p::Status Reset(p2p::BitFrame& frame) override {
    p2p::Result<pong::client::Observation> first = client_.Reset(world_id_);
    if (!first.ok()) return first.status();
    obs_ = std::move(first).value();
    frame.Assign(obs_.frame());
    return p2p::Status::Ok();
  }

  p2p::Status Step(pong::client::Action action, p2p::BitFrame& frame, bool& episode_over) override {
    if (p2p::Status s = client_.Step(world_id_, action, obs_); !s.ok()) return s;
    frame.Assign(obs_.frame());
    episode_over = obs_.episode_over();
    return p2p::Status::Ok();
  }

 private:
  pong::client::Client& client_;
  uint64_t world_id_;
  pong::client::Observation obs_;
};

}  // namespace

p2p::Result<std::unique_ptr<LearnedPerceiver>> LearnPerceptionModel(
    BabblingWorld& world, p2p::Rng& rng, const PerceptionConfig& config) {
  if (p2p::Status s = config.Validate(); !s.ok()) return s;
  p2p::BitFrame frame;
  if (p2p::Status s = world.Reset(frame); !s.ok()) return s;
  const int width = frame.width();
  const int height = frame.height();

  PerceptionLearner learner(config, width, height);
  Babbler babbler(height, config.hold_min_fraction, config.hold_max_fraction);
  learner.BeginEpisode();
  babbler.BeginEpisode();
  learner.Observe(frame);
  bool episode_over = false;
  while (learner.phase() != PerceptionLearner::Phase::kDone) {
    if (episode_over) {
      if (p2p::Status s = world.Reset(frame); !s.ok()) return s;
      episode_over = false;
      learner.BeginEpisode();
      babbler.BeginEpisode();
    } else {
      const auto actions = learner.phase() == PerceptionLearner::Phase::kBackground
                               ? Babbler::BackgroundActions()
                               : Babbler::TrackingActions();
      if (p2p::Status s = world.Step(babbler.Next(actions, rng), frame, episode_over); !s.ok()) {
        return s;
      }
    }
    if (frame.width() != width || frame.height() != height) {
      return p2p::InvalidArgument("the world's frame size changed during the learning period");
    }
    learner.Observe(frame);
  }
  return learner.Finish();
}

p2p::Result<std::unique_ptr<LearnedPerceiver>> LearnPerceptionModel(
    pong::client::Client& client, uint64_t world_id, p2p::Rng& rng,
    const PerceptionConfig& config) {
  ClientWorld world(client, world_id);
  return LearnPerceptionModel(world, rng, config);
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
