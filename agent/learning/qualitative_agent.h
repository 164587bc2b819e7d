#pragma once

// QualitativeAgent: the bootstrapping agent's learner (paper sections II.B-II.D). From the
// surface variables it derives DERIV and DIFF variables (derived_variables.h), abstracts them
// to [-]/[0]/[+] features (feature_set.h) and learns with linear Sarsa(lambda) over those
// features x {up, down, steady} (sarsa_lambda.h), acting greedily with seeded tie-breaking.
//
// Variables (the derived variables) can be enabled and disabled: a disabled variable's
// weights take no part in any value. This is what representation refinement uses
// (refinement.h), and how the single-variable agents (e.g. y_l - y_p alone) are built.
// Allocation-free per step. Not thread-safe.

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "agent/learning/agent.h"
#include "agent/learning/derived_variables.h"
#include "agent/learning/feature_set.h"
#include "agent/learning/sarsa_lambda.h"
#include "common/rng.h"
#include "common/status.h"

namespace bootstrap::learning {

struct QualitativeAgentConfig {
  SarsaConfig sarsa;              // alpha 0.01, gamma 0.9, lambda 0.9
  QualitativeConfig qualitative;  // landmark tolerance
};

class QualitativeAgent final : public Agent {
 public:
  // `surface_names`: perception's surface variables (at least 1); `seed` seeds the
  // tie-breaking Rng. All derived variables start enabled. `config` must be valid (CHECKed).
  QualitativeAgent(std::vector<std::string> surface_names, uint64_t seed,
                   QualitativeAgentConfig config = {});

  Action BeginEpisode(std::span<const double> surface) override;
  std::optional<Action> Step(double reward, std::span<const double> surface,
                             EpisodeEnd end) override;
  void set_learning(bool learning) override { learning_ = learning; }
  bool learning() const override { return learning_; }
  // Names of the enabled derived variables, in variable order.
  std::vector<std::string> VariablesInUse() const override;

  const DerivedVariables& derived() const { return derived_; }
  int num_variables() const { return derived_.size(); }
  bool enabled(int variable) const { return features_.enabled(variable); }
  void set_enabled(int variable, bool on) { features_.set_enabled(variable, on); }
  // Enables exactly the variables whose indices are in `variables`.
  void EnableOnly(std::span<const int> variables);
  // Enables only the derived variable called `name`; kNotFound (listing the names) if none.
  p2p::Status EnableOnly(std::string_view name);

  SarsaLambda& learner() { return sarsa_; }
  const SarsaLambda& learner() const { return sarsa_; }

 private:
  void Observe(std::span<const double> surface);

  DerivedVariables derived_;
  QualitativeFeatureSet features_;
  SarsaLambda sarsa_;
  ActiveFeatures active_;
  p2p::Rng rng_;
  bool learning_ = true;
};

}  // namespace bootstrap::learning
