#pragma once

// ChangeDetector: notices that the learned model of the world stops explaining the frames, the
// trigger of representation iteration (paper section IV; docs/agent.md, "Representation
// iteration"). It reads, per frame, what the perceiver could not explain (FrameEvidence) and
// notices a change when the unexplained lasts longer than pixel noise and the transients of
// the learned world explain:
//
// - an unclaimed component: a live tracker that no learned object's identity claims, supported
//   on at least `unclaimed_frames` frames of an episode. A new moving object gives a signal
//   kNewObject; one whose x and y stay put (a block that appeared: the static background
//   changed, or a wall that went, whose missing pixels are active) kBackground;
// - a static percept that drifts: a learned object whose tracker, on `drift_frames`
//   consecutive clean frames, has a static percept beyond the learning period's tolerance of
//   its learned value (e.g. paddles that changed height but are still re-identified),
//   kStaticDrift.
//
// The detector is pure (frames never reach it) and latches: the first notice is kept, and
// later frames change nothing until the caller builds a new detector for the new model.

#include <cstdint>
#include <optional>
#include <string>

#include "agent/perception/percept.h"
#include "pong/common/status.h"

namespace bootstrap::perception {

// What the perceiver could not explain in one frame (LearnedPerceiver::Evidence).
struct FrameEvidence {
  // The unclaimed live tracker supported in this frame with the most supported frames: its
  // id (-1 when there is none), its supported frames, its current percepts and whether its x
  // and y are static percepts so far.
  int unclaimed_tracker = -1;
  int unclaimed_support = 0;
  PerceptValues unclaimed_values{};
  bool unclaimed_static = false;
  // The first learned object (in object order) whose tracker was supported cleanly in this
  // frame with a static percept beyond tolerance of its learned value, -1 when none; that
  // percept and both values.
  int drifting_object = -1;
  Percept drifting_percept = Percept::kX;
  double drifting_value = 0;
  double learned_value = 0;
};

struct ChangeDetectorConfig {
  // Frames an unclaimed component must be supported in one episode. Range: >= 1.
  int unclaimed_frames = 20;
  // Consecutive clean frames a static percept must be beyond tolerance. Range: >= 1.
  int drift_frames = 10;

  p2p::Status Validate() const;
};

enum class ChangeSignal { kNewObject, kBackground, kStaticDrift };

// "new-object", "background", "static-drift".
std::string ChangeSignalName(ChangeSignal signal);

struct ChangeNotice {
  ChangeSignal signal = ChangeSignal::kNewObject;
  int64_t frame = 0;      // frames observed by the detector before this one (0-based)
  int episode_frame = 0;  // frame within its episode, 0 = the reset frame
  std::string what;       // what was noticed, in words
};

class ChangeDetector {
 public:
  // `config` must be valid (CHECK).
  explicit ChangeDetector(const ChangeDetectorConfig& config = {});

  // The world was reset: the frame count within the episode restarts and so does every run.
  void BeginEpisode();
  // One frame's evidence; returns the notice when this frame is the one that makes it.
  std::optional<ChangeNotice> Observe(const FrameEvidence& evidence);

  const std::optional<ChangeNotice>& notice() const { return notice_; }

 private:
  ChangeDetectorConfig config_;
  int64_t frames_ = 0;
  int episode_frame_ = -1;
  int drift_run_ = 0;
  int drift_object_ = -1;
  std::optional<ChangeNotice> notice_;
};

}  // namespace bootstrap::perception
