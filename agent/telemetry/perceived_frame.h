#pragma once

// PerceivedFrame and FrameSink: what a trial perceived at one frame, handed by TrialTelemetry
// (trial_telemetry.h) to a consumer other than the ZeroMQ publisher, e.g. the dataset recorder
// of `bootstrap-agent --record-dataset` (agent/cli/dataset_recording.h). It is the same view
// the telemetry publishes (every learned object's tracker box and centroid, the qualitative
// values of the derived variables), in plain values, built once per frame without protobuf.

#include <cstdint>
#include <span>
#include <string>

namespace bootstrap::telemetry {

// One learned object in one frame: its tracker's last box and centroid, when it has one.
struct TrackedObject {
  bool tracked = false;  // false: no tracker holds the object (box and centroid unset)
  int left = -1;         // the box, px, inclusive on every side
  int top = -1;
  int right = -1;
  int bottom = -1;
  double x = 0;  // the centroid, px
  double y = 0;
};

// The qualitative value of a derived variable with none: an object not tracked, or a
// derivative on its first frame (learning::DerivedVariables gives NaN).
inline constexpr int8_t kNoQualitativeValue = -128;

// One frame (a reset's or a step's) as the trial perceived it. Views valid for the call.
struct PerceivedFrame {
  bool episode_start = false;  // the episode's first frame, the reset's
  // The perceiver's learned objects (fixed for the trial) and their state this frame.
  std::span<const std::string> object_names;
  std::span<const TrackedObject> objects;
  // The derived variables the agent uses this episode, in variable order (fixed within an
  // episode), and their qualitative values: -1 [-], 0 [0], +1 [+] (learning::Qualify with the
  // agent's tolerance), or kNoQualitativeValue. Empty for an agent that is not qualitative.
  std::span<const std::string> variables;
  std::span<const int8_t> qualitative;
};

// Receives every frame a trial's agent perceives, after its perceiver took the frame in.
class FrameSink {
 public:
  virtual ~FrameSink() = default;
  virtual void Perceived(const PerceivedFrame& frame) = 0;
};

}  // namespace bootstrap::telemetry
