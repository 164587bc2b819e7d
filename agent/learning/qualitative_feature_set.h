#pragma once

// QualitativeFeatureSet: the qualitative feature set QF (paper section II.C-D). Each of n
// variables contributes three binary features, one per qualitative value; feature
// 3 * variable + Qual is on when the variable has that qualitative value. So in any state at
// most one feature per variable is active; a variable contributes none when its value is NaN
// (not tracked) or when it is disabled.
//
// Variables can be disabled (a mask) for representation refinement: a disabled variable's
// features are never active, which disables its weights in every value Q(s, a) without
// touching them. Allocation-free per step. Not thread-safe.

#include <span>
#include <vector>

#include "agent/learning/active_features.h"
#include "agent/learning/qualitative.h"

namespace bootstrap::learning {

class QualitativeFeatureSet {
 public:
  // `num_variables` >= 0; all enabled. `config` must be valid (CHECKed).
  explicit QualitativeFeatureSet(int num_variables, QualitativeConfig config = {});

  int num_variables() const { return static_cast<int>(enabled_.size()); }
  // 3 * num_variables().
  int num_features() const { return kNumQuals * num_variables(); }
  const QualitativeConfig& config() const { return config_; }

  // The index of `variable`'s feature for qualitative value `q`.
  static constexpr int FeatureIndex(int variable, Qual q) {
    return kNumQuals * variable + static_cast<int>(q);
  }

  bool enabled(int variable) const { return enabled_[static_cast<size_t>(variable)] != 0; }
  void set_enabled(int variable, bool on) { enabled_[static_cast<size_t>(variable)] = on; }
  void EnableAll();
  int num_enabled() const;

  // A buffer able to hold any state's active features (capacity num_variables()).
  ActiveFeatures MakeBuffer() const { return ActiveFeatures(num_variables()); }
  // Fills `out` with the active features of `values` (aligned with the variables, CHECKed),
  // in variable order. `out` needs capacity >= num_variables().
  void Compute(std::span<const double> values, ActiveFeatures& out) const;

 private:
  QualitativeConfig config_;
  std::vector<unsigned char> enabled_;
};

}  // namespace bootstrap::learning
