#pragma once

// LinearSarsaAgent: what the qualitative and the tile-coding agents share. Each step it
// updates the derived variables (DERIV/DIFF) from the surface values, asks its subclass which
// features the state activates, and runs linear Sarsa(lambda) over them (greedy, seeded
// tie-breaking); with learning off it acts greedily without touching weights or traces.
// A subclass only defines ComputeFeatures. Not thread-safe.

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "agent/learning/active_features.h"
#include "agent/learning/agent.h"
#include "agent/learning/derived_variables.h"
#include "agent/learning/sarsa_lambda.h"
#include "pong/common/rng.h"

namespace bootstrap::learning {

class LinearSarsaAgent : public Agent {
 public:
  Action BeginEpisode(std::span<const double> surface) final;
  std::optional<Action> Step(double reward, std::span<const double> surface, EpisodeEnd end) final;
  void set_learning(bool learning) final { learning_ = learning; }
  bool learning() const final { return learning_; }

  const DerivedVariables& derived() const { return derived_; }
  SarsaLambda& learner() { return sarsa_; }
  const SarsaLambda& learner() const { return sarsa_; }

 protected:
  // `surface_names`: perception's surface variables (at least 1, CHECKed); the learner has
  // `num_features` features of which at most `max_active` are active in any state; `seed`
  // seeds the tie-breaking Rng. `sarsa` must be valid (CHECKed).
  LinearSarsaAgent(std::vector<std::string> surface_names, int num_features, int max_active,
                   const SarsaConfig& sarsa, uint64_t seed);

  // Fills `active` with the features of the current state: `surface` are its surface values
  // and derived() already holds its derived values.
  virtual void ComputeFeatures(std::span<const double> surface, ActiveFeatures& active) = 0;

 private:
  void Observe(std::span<const double> surface);

  DerivedVariables derived_;
  SarsaLambda sarsa_;
  ActiveFeatures active_;
  p2p::Rng rng_;
  bool learning_ = true;
};

}  // namespace bootstrap::learning
