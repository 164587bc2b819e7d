#pragma once

// Agent: a policy (learning or not) driven one step at a time by surface variable values,
// the interface every agent kind of a trial implements (random, qualitative Sarsa(lambda),
// tile coding). The agent never sees frames or ground truth, only the surface variables
// perception reports, the reward and whether the episode ended.
//
// Protocol per episode: a = BeginEpisode(first values); then after acting with a and
// observing reward r and the new values, a = Step(r, values, end) until `end` is not
// kContinuing, when Step returns nullopt. Not thread-safe.

#include <optional>
#include <span>
#include <string>
#include <vector>

#include "agent/core/action.h"
#include "agent/learning/episode_end.h"

namespace bootstrap::learning {

class Agent {
 public:
  virtual ~Agent() = default;

  // Starts an episode in the state described by `surface` (aligned with the surface variable
  // names the agent was built for; NaN = not tracked) and returns the first action.
  virtual Action BeginEpisode(std::span<const double> surface) = 0;
  // Reports the outcome of the last action; returns the next action, or nullopt when `end`
  // says the episode is over (after the final update when learning).
  virtual std::optional<Action> Step(double reward, std::span<const double> surface,
                                     EpisodeEnd end) = 0;

  // Learning on (default) updates the policy every step; off acts greedily on the current
  // policy without changing it (refinement's evaluation episodes). Change between episodes.
  virtual void set_learning(bool learning) = 0;
  virtual bool learning() const = 0;

  // The state variables the policy currently uses, for reports (empty for the random agent).
  virtual std::vector<std::string> VariablesInUse() const = 0;
};

}  // namespace bootstrap::learning
