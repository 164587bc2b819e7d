#pragma once

// PerceptionLearner: the learning period as a consumer of frames, independent of where they
// come from (LearnPerception feeds it from a world through the client; tests may feed it
// hand-made or locally rendered frames).
//
// Phases: kBackground for config.background_steps frames (each votes for the per-pixel mode),
// then kTracking for config.tracking_steps frames (components against the learned background,
// trackers, S and D), then kDone: Finish() discovers the persistent objects and returns the
// ready perceiver.

#include <memory>
#include <optional>

#include "agent/perception/background_model.h"
#include "agent/perception/components.h"
#include "agent/perception/learned_perceiver.h"
#include "agent/perception/perception_config.h"
#include "agent/perception/tracker_set.h"
#include "common/bit_frame.h"
#include "common/status.h"

namespace bootstrap::perception {

class PerceptionLearner {
 public:
  enum class Phase { kBackground, kTracking, kDone };

  // Learns for frames of width x height; `config` must be valid (CHECK).
  PerceptionLearner(const PerceptionConfig& config, int width, int height);

  // The world was reset: objects jump, so the trackers start afresh.
  void BeginEpisode();
  // One frame of the current phase (not kDone; CHECK), of the learner's size.
  void Observe(p2p::BitFrameView frame);

  Phase phase() const { return phase_; }
  const BackgroundModel& background_model() const { return background_model_; }
  // The learned background (set once the background phase is over).
  const std::optional<p2p::BitFrame>& background() const { return background_; }
  // Every tracker of the tracking period so far (retired ones first, then the live ones).
  std::vector<Tracker> TrackingTrackers() const;

  // After kDone: the perceiver, or kFailedPrecondition when no persistent object was found
  // (e.g. nothing moved during the learning period).
  p2p::Result<std::unique_ptr<LearnedPerceiver>> Finish() const;

 private:
  PerceptionConfig config_;
  int width_;
  int height_;
  Phase phase_ = Phase::kBackground;
  BackgroundModel background_model_;
  std::optional<p2p::BitFrame> background_;
  std::optional<TrackerSet> trackers_;
  ComponentLabeler labeler_;
  int64_t tracking_frames_ = 0;
};

}  // namespace bootstrap::perception
