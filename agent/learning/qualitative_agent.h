#pragma once

// QualitativeAgent: the bootstrapping agent's learner (paper sections II.B-II.D). From the
// surface variables it derives DERIV and DIFF variables (derived_variables.h), abstracts them
// to [-]/[0]/[+] features (qualitative_feature_set.h) and learns with linear Sarsa(lambda) over
// those features x {up, down, steady} (sarsa_lambda.h), acting greedily with seeded tie-breaking.
//
// Variables (the derived variables) can be enabled and disabled: a disabled variable's
// weights take no part in any value. This is what representation refinement uses
// (refinement.h), and how the single-variable agents (e.g. y_l - y_p alone) are built.
// Allocation-free per step. Not thread-safe.

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "agent/learning/linear_sarsa_agent.h"
#include "agent/learning/qualitative_feature_set.h"
#include "pong/common/status.h"

namespace bootstrap::learning {

struct QualitativeAgentConfig {
  SarsaConfig sarsa;              // alpha 0.01, gamma 0.9, lambda 0.9
  QualitativeConfig qualitative;  // landmark tolerance
};

class QualitativeAgent final : public LinearSarsaAgent {
 public:
  // `surface_names`: perception's surface variables (at least 1); `seed` seeds the
  // tie-breaking Rng. All derived variables start enabled. `config` must be valid (CHECKed).
  QualitativeAgent(const std::vector<std::string>& surface_names, uint64_t seed,
                   QualitativeAgentConfig config = {});

  // Names of the enabled derived variables, in variable order.
  std::vector<std::string> VariablesInUse() const override;

  int num_variables() const { return derived().size(); }
  const QualitativeConfig& qualitative_config() const { return features_.config(); }
  bool enabled(int variable) const { return features_.enabled(variable); }
  void set_enabled(int variable, bool on) { features_.set_enabled(variable, on); }
  // Enables exactly the variables whose indices are in `variables`.
  void EnableOnly(std::span<const int> variables);
  // Enables only the derived variable `variable`; kNotFound (listing the names) if it is not
  // one of this agent's derived variables.
  p2p::Status EnableOnly(const Variable& variable);

 private:
  void ComputeFeatures(std::span<const double> surface, ActiveFeatures& active) override;

  QualitativeFeatureSet features_;
};

}  // namespace bootstrap::learning
