#include "tests/perception/local_learning.h"

#include "agent/perception/babbler.h"
#include "agent/perception/learning_period.h"

namespace bootstrap::perception::test_support {

namespace {

// An in-process world, rendered here: what the agent would see through a server.
class LocalWorld final : public PixelWorld {
 public:
  explicit LocalWorld(pong::world::World& world) : world_(world) {}

  p2p::Status Reset(std::optional<uint64_t> seed) override {
    if (seed) {
      world_.Reset(*seed);
    } else {
      world_.Reset();
    }
    reward_ = 0;
    world_.Render(frame_);
    return p2p::Status::Ok();
  }
  p2p::Status Step(Action action) override {
    reward_ = world_.Step(action).reward;
    world_.Render(frame_);
    return p2p::Status::Ok();
  }
  p2p::BitFrameView frame() const override { return frame_; }
  double reward() const override { return reward_; }
  bool terminated() const override { return world_.state().terminated; }
  bool truncated() const override { return world_.state().truncated; }

 private:
  pong::world::World& world_;
  p2p::BitFrame frame_;
  double reward_ = 0;
};

}  // namespace

LocalLearning LearnLocally(const pong::world::WorldConfig& world_config, uint64_t seed,
                           const PerceptionConfig& config) {
  return LearnLocally(world_config, seed, p2p::DeriveSeed(seed, "agent"), config);
}

LocalLearning LearnLocally(const pong::world::WorldConfig& world_config, uint64_t world_seed,
                           uint64_t babble_seed, const PerceptionConfig& config) {
  pong::world::World world = pong::world::World::Create(world_config, world_seed).value();
  p2p::Rng rng(babble_seed);
  LocalWorld local(world);
  auto perceiver = LearnPerception(local, rng, config);
  return {std::move(world), perceiver.ok() ? std::move(perceiver).value() : nullptr};
}

LocalPeriod RunLearningPeriodLocally(const pong::world::WorldConfig& world_config,
                                     uint64_t world_seed, uint64_t babble_seed,
                                     const PerceptionConfig& config) {
  pong::world::World world = pong::world::World::Create(world_config, world_seed).value();
  p2p::Rng rng(babble_seed);
  LocalWorld local(world);
  // LearnPerception's loop, keeping the period.
  (void)local.Reset(std::nullopt);
  auto period = std::make_unique<LearningPeriod>(config, world_config.width, world_config.height);
  Babbler babbler(world_config.height, config.hold_min_fraction, config.hold_max_fraction);
  period->BeginEpisode();
  babbler.BeginEpisode();
  period->Observe(local.frame());
  while (period->phase() != LearningPeriod::Phase::kDone) {
    if (local.episode_over()) {
      (void)local.Reset(std::nullopt);
      period->BeginEpisode();
      babbler.BeginEpisode();
    } else {
      const auto actions = period->phase() == LearningPeriod::Phase::kBackground
                               ? Babbler::BackgroundActions()
                               : Babbler::TrackingActions();
      (void)local.Step(babbler.Next(actions, rng));
    }
    period->Observe(local.frame());
  }
  return {std::move(world), std::move(period)};
}

}  // namespace bootstrap::perception::test_support
