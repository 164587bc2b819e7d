#include "tests/perception/local_learning.h"

#include "agent/perception/learning_period.h"

namespace bootstrap::perception::testing {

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
  pong::world::World world = pong::world::World::Create(world_config, seed).value();
  p2p::Rng rng(p2p::DeriveSeed(seed, "agent"));
  LocalWorld local(world);
  auto perceiver = LearnPerception(local, rng, config);
  return {std::move(world), perceiver.ok() ? std::move(perceiver).value() : nullptr};
}

}  // namespace bootstrap::perception::testing
