#pragma once

// Carrying what still holds into a new representation (representation iteration, docs/agent.md):
// the weights of the derived variables that persist from one qualitative agent to another,
// keyed by what each variable is (its derivation over named surface variables, Variable::Name:
// "d(y_l)", "y_l - y_p"), never by its position in the feature vector, which changes when
// surface variables are added or dropped.

#include <string>
#include <vector>

#include "agent/learning/qualitative_agent.h"

namespace bootstrap::learning {

// The derived variables of the old and the new representation, by name, each list in the
// order of the agent it comes from.
struct WeightTransfer {
  std::vector<std::string> kept;     // in both: their weights were carried over
  std::vector<std::string> added;    // only in `to`: their weights start at 0
  std::vector<std::string> dropped;  // only in `from`: their weights are gone
};

// Copies, for every derived variable of `to` that `from` also has, the weights of its three
// qualitative features for every action; `to`'s other weights are left as they are (0 for a
// new agent). Traces are not carried (they are cleared at every episode start anyway).
WeightTransfer CarryWeights(const QualitativeAgent& from, QualitativeAgent& to);

// The same comparison without copying (a representation built from scratch).
WeightTransfer CompareVariables(const QualitativeAgent& from, const QualitativeAgent& to);

}  // namespace bootstrap::learning
