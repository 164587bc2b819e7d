#pragma once

// Computational scientific discovery (paper section II.B, Table II): the derived variables of
// a set of surface variables, built by two heuristics that know nothing about the variables:
//
//   DERIV: d(s_i) for every surface variable s_i, in the surface order, named "d(<s_i>)";
//   DIFF:  s_i - s_j for every pair i < j, in lexicographic pair order, named "<s_i> - <s_j>".
//
// On the default world's surface variables {y_l, y_r, x_p, y_p} (perception's order) this
// gives exactly the 10 variables of Table II:
//   d(y_l), d(y_r), d(x_p), d(y_p),
//   y_l - y_r, y_l - x_p, y_l - y_p, y_r - x_p, y_r - y_p, x_p - y_p.
//
// Values, per step, in the surface variables' units (pixels):
// - A difference is NaN when either operand is NaN (an object not tracked this frame).
// - A derivative is the backward difference d(s)_t = s_t - s_(t-1), pixels per step. It is
//   NaN on an object's first frame (the first frame of an episode, or the first frame after
//   its tracker was lost and perception reported NaN), because no previous value exists:
//   no velocity is invented. A NaN derived variable contributes no qualitative feature.
//
// Allocation-free per step: Update() writes into a buffer sized once at construction.
// Not thread-safe; one per agent.

#include <optional>
#include <span>
#include <string>
#include <vector>

#include "agent/learning/variable.h"

namespace bootstrap::learning {

class DerivedVariables {
 public:
  // `surface_names`: the surface variables in perception's order; n of them give
  // n + n * (n - 1) / 2 derived variables.
  explicit DerivedVariables(std::vector<std::string> surface_names);

  const std::vector<std::string>& surface_names() const { return surface_names_; }
  // The derived variables, DERIV first then DIFF, aligned with values(), and their names.
  const std::vector<Variable>& variables() const { return variables_; }
  const std::vector<std::string>& names() const { return names_; }
  int size() const { return static_cast<int>(names_.size()); }
  // Index of `variable` among the derived variables, or nullopt (also for a surface one).
  std::optional<int> Find(const Variable& variable) const;

  // Forgets the previous frame: the next Update() is an episode's first frame (derivatives
  // NaN). Call after every reset.
  void BeginEpisode();
  // Computes the derived values of one frame. `surface` is aligned with surface_names()
  // (CHECKed); NaN = not tracked.
  void Update(std::span<const double> surface);
  // The values of the last Update(), aligned with names(); all NaN before the first one.
  std::span<const double> values() const { return values_; }

 private:
  std::vector<std::string> surface_names_;
  std::vector<Variable> variables_;
  std::vector<std::string> names_;
  std::vector<double> previous_;  // last frame's surface values (NaN = none)
  std::vector<double> values_;
};

}  // namespace bootstrap::learning
