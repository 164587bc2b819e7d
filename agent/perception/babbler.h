#pragma once

// Babbler: the motor-babbling policy of the learning period (paper section II.A).
//
// Policy: draw an action uniformly from the allowed set and hold it for a number of steps
// drawn uniformly from [hold_min_fraction, hold_max_fraction] x frame height (at least 1),
// then draw again; every episode start draws afresh. Long holds make the paddles sweep across
// the field and rest against the walls instead of hovering where a reset put them.
// - Background period: up and down only. Steady would leave a paddle resting at its
//   (central) start position, and pixels it covers could be learned as background.
// - Tracking period: up, down and steady, so every object is also seen at rest.
// Deterministic given the Rng.

#include <cstdint>
#include <span>

#include "agent/core/action.h"
#include "pong/common/rng.h"

namespace bootstrap::perception {

class Babbler {
 public:
  // Actions to babble for the background and the tracking periods.
  static std::span<const Action> BackgroundActions();
  static std::span<const Action> TrackingActions();

  // Holds last [min_fraction, max_fraction] x frame_height steps (validated config values:
  // 0 < min <= max; frame_height > 0).
  Babbler(int frame_height, double hold_min_fraction, double hold_max_fraction);

  // Call at every episode start: the next action is drawn afresh.
  void BeginEpisode() { remaining_ = 0; }
  // The action for this step, from `actions` (non-empty).
  Action Next(std::span<const Action> actions, p2p::Rng& rng);

  int min_hold() const { return min_hold_; }
  int max_hold() const { return max_hold_; }

 private:
  int min_hold_;
  int max_hold_;
  int remaining_ = 0;
  Action current_ = Action::kSteady;
};

}  // namespace bootstrap::perception
