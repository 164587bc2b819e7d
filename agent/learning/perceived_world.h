#pragma once

// PerceivedWorld: a PixelWorld (the agent's port to a world) seen through a Perceiver, as an
// Environment of surface variables: every frame the world shows is given to the perceiver,
// whose surface values are what the agent sees. This is how every episode of the agent runs,
// whatever carries the world (a pong-server over the network client, or an in-process world
// in tests). No ground truth.
//
// Borrows the world and the perceiver (they must outlive it). Allocates nothing per step.
// Not thread-safe.

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "agent/core/perceiver.h"
#include "agent/core/pixel_world.h"
#include "agent/learning/environment.h"

namespace bootstrap::learning {

class PerceivedWorld final : public Environment {
 public:
  // `perceiver` may be null: then there are no surface variables (the random agent).
  PerceivedWorld(PixelWorld& world, Perceiver* perceiver);

  const std::vector<std::string>& surface_variable_names() const override;
  p2p::Status Reset(std::optional<uint64_t> seed) override;
  p2p::Status Step(Action action) override;
  std::span<const double> surface_values() const override;
  double reward() const override { return world_.reward(); }
  EpisodeEnd end() const override;

 private:
  PixelWorld& world_;
  Perceiver* perceiver_;
  std::vector<std::string> no_names_;
};

}  // namespace bootstrap::learning
