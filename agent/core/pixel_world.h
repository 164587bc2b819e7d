#pragma once

// PixelWorld: the agent's one port to a world. The agent sees nothing but what this gives:
// a binary frame, the reward of its last action and whether the episode is over. The
// learning period (perception) and the episodes (learning) both run against it. The runtime
// adapts a pong-server world over the network client (runtime/client_world.h); tests adapt
// an in-process world. Not thread-safe.

#include <cstdint>
#include <optional>

#include "agent/core/action.h"
#include "pong/common/bit_frame.h"
#include "pong/common/status.h"

namespace bootstrap {

class PixelWorld {
 public:
  virtual ~PixelWorld() = default;

  // Starts a new episode (reseeding the world first when `seed` is set, so the same seed
  // gives the same episode start); afterwards frame() is its first frame, reward() is 0 and
  // neither terminated() nor truncated(). Errors (e.g. the server is gone) come back as a
  // Status.
  virtual p2p::Status Reset(std::optional<uint64_t> seed = std::nullopt) = 0;
  // Takes one action in a running episode; afterwards frame(), reward(), terminated() and
  // truncated() describe its outcome.
  virtual p2p::Status Step(Action action) = 0;

  // The current frame. The view stays valid until the next Reset or Step.
  virtual p2p::BitFrameView frame() const = 0;
  // The reward of the last Step (0 after Reset).
  virtual double reward() const = 0;
  // The episode ended (the puck left the field): a terminal state.
  virtual bool terminated() const = 0;
  // The episode was cut at the step cap: not a terminal state.
  virtual bool truncated() const = 0;

  bool episode_over() const { return terminated() || truncated(); }
};

}  // namespace bootstrap
