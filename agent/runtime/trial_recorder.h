#pragma once

// TrialRecorder: what records a trial as it runs (an experiment's --record-dataset,
// agent/cli/dataset_recording.h). RunTrial sends the trial's Reset and Step calls through the
// channel Begin returns, hands it every frame the agent perceives (TrialSpec::perceived) and
// each learning episode's record, and ends it with the trial's outcome. A trial run again
// from its spec (after a lost server) begins it again: it starts over. The recorder only sees
// what passes; the trial's result does not depend on it.

#include "agent/core/episode_record.h"
#include "agent/runtime/step_channel.h"
#include "agent/telemetry/perceived_frame.h"
#include "pong/common/status.h"

namespace bootstrap::runtime {

class TrialRecorder : public telemetry::FrameSink {
 public:
  // The trial starts (again): its calls go through the returned channel, which passes them on
  // to `inner` (borrowed until End). An error fails the trial.
  virtual p2p::Result<StepChannel*> Begin(StepChannel& inner) = 0;
  // After each learning episode (and each counted evaluation episode).
  virtual void EpisodeEnded(const EpisodeRecord& record) = 0;
  // The trial ended with `trial` (OK when it completed). Returns the recording's first error,
  // or OK: a completed trial whose recording failed fails with it.
  virtual p2p::Status End(const p2p::Status& trial) = 0;
};

}  // namespace bootstrap::runtime
