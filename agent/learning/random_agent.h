#pragma once

// RandomAgent: motor babbling, the baseline of paper Fig. 5. Every action is drawn uniformly
// from {up, down, steady} with its own seeded Rng; it ignores the surface variables and
// never learns.

#include <cstdint>

#include "agent/learning/agent.h"
#include "pong/common/rng.h"

namespace bootstrap::learning {

class RandomAgent final : public Agent {
 public:
  explicit RandomAgent(uint64_t seed) : rng_(seed) {}

  Action BeginEpisode(std::span<const double> surface) override;
  std::optional<Action> Step(double reward, std::span<const double> surface,
                             EpisodeEnd end) override;
  void set_learning(bool) override {}
  bool learning() const override { return false; }
  std::vector<std::string> VariablesInUse() const override { return {}; }

 private:
  Action Draw();
  p2p::Rng rng_;
};

}  // namespace bootstrap::learning
