#pragma once

// A trial's spec for the runtime tests: its agent kind, its episodes, and the world and agent
// seeds derived from one seed the way `bootstrap-agent train --seed` derives them. Header-only:
// for tests that link the agent's runtime (pong::test_support itself does not).

#include <cstdint>

#include "agent/runtime/trial.h"
#include "pong/common/rng.h"

namespace bootstrap::testing {

inline runtime::TrialSpec Spec(runtime::AgentKind kind, int episodes, uint64_t seed) {
  runtime::TrialSpec spec;
  spec.kind = kind;
  spec.episodes = episodes;
  spec.world_seed = p2p::DeriveSeed(seed, "world");
  spec.agent_seed = p2p::DeriveSeed(seed, "agent");
  return spec;
}

}  // namespace bootstrap::testing
