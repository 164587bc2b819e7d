#pragma once

// The agent's motor signal: three actions that move both paddles together (paper Fig. 2).
// It is Pong's one Action type (pong/common/action.h), which the world and the client use too:
// the agent's world port hands it to the client as it is.

#include <array>

#include "pong/common/action.h"

namespace bootstrap {

// The agent's one action type (the perception's babbling, the learners and the world port
// all use it). An action converts to and from its index with ActionIndex/ActionFromIndex.
using p2p::Action;
using p2p::ActionFromIndex;
using p2p::ActionIndex;
using p2p::ActionName;
using p2p::kNumActions;

// Per-action values, e.g. Q_s(b) for the three actions, indexed by ActionIndex().
using ActionValues = std::array<double, kNumActions>;

}  // namespace bootstrap
