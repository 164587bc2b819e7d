#pragma once

// Variable: a state variable named by what it is, not by a string: a surface variable that
// perception reports (e.g. y_l), the DERIV of one (d(y_l)) or the DIFF of two (y_l - y_p)
// (derived_variables.h). Command lines and experiment files spell variables as text;
// ParseVariable reads that text once, and everything after works with the typed value.

#include <string>
#include <string_view>

#include "pong/common/status.h"

namespace bootstrap::learning {

struct Variable {
  enum class Kind {
    kSurface,  // `first`, as perception reports it
    kDeriv,    // d(first): the backward difference of `first`, px per step
    kDiff,     // first - second
  };
  Kind kind = Kind::kSurface;
  std::string first;   // a surface variable's name
  std::string second;  // kDiff only

  static Variable Surface(std::string name) { return {Kind::kSurface, std::move(name), {}}; }
  static Variable Deriv(std::string of) { return {Kind::kDeriv, std::move(of), {}}; }
  static Variable Diff(std::string a, std::string b) {
    return {Kind::kDiff, std::move(a), std::move(b)};
  }

  bool derived() const { return kind != Kind::kSurface; }
  // The canonical spelling: "y_l", "d(y_l)" or "y_l - y_p" (DerivedVariables' names).
  std::string Name() const;

  friend bool operator==(const Variable&, const Variable&) = default;
};

// Reads "d(s)", "a - b" or a surface name "s", where names are letters, digits and '_'
// (spaces around '-' are optional). kInvalidArgument naming the text and the accepted forms
// otherwise.
p2p::Result<Variable> ParseVariable(std::string_view text);

}  // namespace bootstrap::learning
