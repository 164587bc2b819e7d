#pragma once

// Environment: what an agent's episodes run against - the world seen through perception,
// reduced to surface variables, a reward and the episode's end. The agent's one implementation
// is PerceivedWorld (perceived_world.h: a PixelWorld seen through a Perceiver); unit tests
// implement small surface-level stand-ins with the same interface. Not thread-safe.

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "agent/core/action.h"
#include "agent/learning/episode_end.h"
#include "pong/common/status.h"

namespace bootstrap::learning {

class Environment {
 public:
  virtual ~Environment() = default;

  // The surface variables' names, fixed for the environment's life.
  virtual const std::vector<std::string>& surface_variable_names() const = 0;

  // Starts a new episode; afterwards surface_values() describe its first frame, reward() is
  // 0 and end() kContinuing. With `seed` the world is reseeded first, so the same seed gives
  // the same episode start (refinement evaluates every variable on the same episodes).
  // Errors (e.g. the server is gone) come back as a Status.
  virtual p2p::Status Reset(std::optional<uint64_t> seed) = 0;
  // Takes one action in a running episode; afterwards surface_values(), reward() and end()
  // describe its outcome.
  virtual p2p::Status Step(Action action) = 0;

  // Current values aligned with surface_variable_names(); NaN = not tracked. The span stays
  // valid until the next Reset/Step.
  virtual std::span<const double> surface_values() const = 0;
  virtual double reward() const = 0;
  virtual EpisodeEnd end() const = 0;
};

}  // namespace bootstrap::learning
