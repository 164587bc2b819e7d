#pragma once

// How a step left the episode: still running, ended by the world (terminated: the puck left)
// or cut off at the step cap (truncated: not a terminal state, the value of the last state is
// still bootstrapped).

#include <cstdint>

namespace bootstrap::learning {

enum class EpisodeEnd : uint8_t {
  kContinuing,  // the episode goes on
  kTerminated,  // a true terminal state: no future reward, no bootstrap
  kTruncated,   // cut off at the step cap: the last state is not terminal
};

}  // namespace bootstrap::learning
