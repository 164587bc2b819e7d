#pragma once

// The learning period (paper section II.A): what the agent does before it learns a policy.
//
// LearnPerception runs it over a world: it resets the world, babbles (babbler.h) for
// config.background_steps frames to learn the per-pixel mode, then for config.tracking_steps
// frames to form trackers and split static and dynamic percepts, resetting the world whenever
// an episode ends, and returns the ready perceiver. On the default config that is 3,500 steps,
// about a second against a local server.
//
// LearningPeriod is the same period as a consumer of frames, independent of where they come
// from (LearnPerception feeds it from a PixelWorld; tests may feed it hand-made frames).
// Phases: kBackground for config.background_steps frames (each votes for the per-pixel mode),
// then kTracking for config.tracking_steps frames (components against the learned background,
// trackers, S and D), then kDone: Finish() discovers the persistent objects and returns the
// ready perceiver.

#include <memory>
#include <optional>

#include "agent/core/pixel_world.h"
#include "agent/perception/background_model.h"
#include "agent/perception/components.h"
#include "agent/perception/learned_perceiver.h"
#include "agent/perception/perception_config.h"
#include "agent/perception/tracker_set.h"
#include "pong/common/bit_frame.h"
#include "pong/common/rng.h"
#include "pong/common/status.h"

namespace bootstrap::perception {

class LearningPeriod {
 public:
  enum class Phase { kBackground, kTracking, kDone };

  // Learns for frames of width x height; `config` must be valid (CHECK).
  LearningPeriod(const PerceptionConfig& config, int width, int height);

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

// Runs the learning period on `world` (see the file comment), drawing the babbling from `rng`.
// Errors: kInvalidArgument for a bad config or a frame size that changes; the world's Status
// when it fails; kFailedPrecondition when no persistent object was found. On return the world
// is mid-episode in an arbitrary state: Reset it and call BeginEpisode() before use.
p2p::Result<std::unique_ptr<LearnedPerceiver>> LearnPerception(PixelWorld& world, p2p::Rng& rng,
                                                               const PerceptionConfig& config = {});

}  // namespace bootstrap::perception
