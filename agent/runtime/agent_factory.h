#pragma once

// MakeAgent: the learning::Agent a trial of a given AgentKind runs (trial.h), built over the
// surface variables perception found.
//
//   random        RandomAgent
//   full          QualitativeAgent, every derived variable (Table II on the default world)
//   loi, loo      the same; RunTrial refines it at the threshold
//   iterating, scratch  the same as loi's first representation (iterating_trial.h builds
//                 the later ones)
//   qual-derived  QualitativeAgent with "y_l - y_p" alone (y_paddle - y_puck; the paddles
//                 move together, so y_l stands for y_paddle)
//   tile-derived  TileCodingAgent over "y_l - y_p"
//   tile-surface  TileCodingAgent over ("y_p", "y_l")
//   single        QualitativeAgent with TrialSpec::variable alone (a derived variable)
//   landmarks     LandmarkAgent: every derived variable, learning landmarks besides 0

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "agent/learning/agent.h"
#include "agent/learning/variable.h"
#include "agent/runtime/trial.h"
#include "pong/common/status.h"

namespace bootstrap::runtime {

// The derived variable standing for y_paddle - y_puck, and the surface ones for the puck and
// the paddle, under perception's naming (agent/core/perceiver.h).
learning::Variable PaddleMinusPuck();
learning::Variable PuckY();
learning::Variable PaddleY();

// kNotFound (listing what exists) when a variable is not among those perception found;
// kInvalidArgument for no `variable` with kSingleVariable. `seed` seeds the agent's Rng.
p2p::Result<std::unique_ptr<learning::Agent>> MakeAgent(
    AgentKind kind, const std::vector<std::string>& surface_names, uint64_t seed,
    const std::optional<learning::Variable>& variable = std::nullopt);

}  // namespace bootstrap::runtime
