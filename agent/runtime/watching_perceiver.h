#pragma once

// WatchingPerceiver: a Perceiver that also says when its model stopped explaining the frames,
// what representation iteration (iterating_trial.h) runs on. Perception's (the learned
// perceiver watched by a ChangeDetector) is the agent's; the experiment's reference arm brings
// its own (agent/experiment/ground_truth_perceiver.h).

#include <cstdint>
#include <optional>
#include <string>

#include "agent/core/perceiver.h"
#include "agent/perception/change_detector.h"

namespace bootstrap::runtime {

class WatchingPerceiver : public Perceiver {
 public:
  // The first change noticed since construction, if any.
  virtual const std::optional<perception::ChangeNotice>& notice() const = 0;
  // Frames observed since construction (ChangeNotice::frame counts the same frames).
  virtual int64_t frames() const = 0;
  // What it perceives, in words, for the events.
  virtual std::string Describe() const = 0;
};

}  // namespace bootstrap::runtime
