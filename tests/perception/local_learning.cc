#include "tests/perception/local_learning.h"

#include "agent/perception/bootstrap.h"

namespace bootstrap::perception::testing {

pong::world::Action ToWorld(pong::client::Action a) {
  return static_cast<pong::world::Action>(static_cast<uint8_t>(a));
}

namespace {

// An in-process world, rendered here: what the agent would see through a server.
class LocalWorld final : public BabblingWorld {
 public:
  explicit LocalWorld(pong::world::World& world) : world_(world) {}

  p2p::Status Reset(p2p::BitFrame& frame) override {
    world_.Reset();
    world_.Render(frame);
    return p2p::Status::Ok();
  }

  p2p::Status Step(pong::client::Action action, p2p::BitFrame& frame, bool& episode_over) override {
    world_.Step(ToWorld(action));
    world_.Render(frame);
    episode_over = world_.episode_over();
    return p2p::Status::Ok();
  }

 private:
  pong::world::World& world_;
};

}  // namespace

LocalLearning LearnLocally(const pong::world::WorldConfig& world_config, uint64_t seed,
                           const PerceptionConfig& config) {
  pong::world::World world = pong::world::World::Create(world_config, seed).value();
  p2p::Rng rng(p2p::DeriveSeed(seed, "agent"));
  LocalWorld local(world);
  auto perceiver = LearnPerceptionModel(local, rng, config);
  return {std::move(world), perceiver.ok() ? std::move(perceiver).value() : nullptr};
}

}  // namespace bootstrap::perception::testing
