#pragma once

// Perceiver: the agent's whole perception, from binary frames to surface variables
// (paper section II.A; docs/agent.md). It knows nothing of the world's rules:
// it learns a static-world model, finds connected components of active pixels, tracks them,
// splits each tracked object's percepts into static and dynamic ones, and exposes the dynamic
// percepts of the persistent objects as named surface variables in a stable order.
//
// Lifecycle: the learning period (agent/perception/learning_period.h) over a world returns
// a ready Perceiver; from then on call BeginEpisode() after every reset and Observe() on every
// frame, then read surface_values(). Not thread-safe; one per agent.
//
// CONTRACT between perception and learning (agent/learning, agent/runtime). Extend it, do not
// break it.

#include <span>
#include <string>
#include <vector>

#include "pong/common/bit_frame.h"

namespace bootstrap {

class Perceiver {
 public:
  virtual ~Perceiver() = default;

  // Marks an episode boundary: the world was reset, objects jump to their start positions.
  // New trackers are re-identified with the known objects by their static percepts.
  virtual void BeginEpisode() = 0;
  // Processes one frame (same size as the learning-period frames).
  virtual void Observe(p2p::BitFrameView frame) = 0;

  // Names of the surface variables, e.g. {"y_l", "y_r", "x_p", "y_p"} on the default world:
  // "<percept>_<object>", objects named from their percepts (an object whose x is static is
  // "l" or "r" by the half of the frame it is in; an object moving in x and y is "p"; further
  // ones get a numeric suffix). Stable order: static-x objects left to right, then the
  // movers; within an object x before y. Fixed after the learning period.
  virtual const std::vector<std::string>& surface_variable_names() const = 0;
  // Current values, aligned with surface_variable_names(), in pixels (centroids). NaN where
  // the object is not tracked in the current frame (not yet seen this episode, or lost for
  // more than the persistence limit).
  virtual std::span<const double> surface_values() const = 0;
};

}  // namespace bootstrap
