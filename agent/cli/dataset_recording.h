#pragma once

// --record-dataset: the agent's own episodes as a Minari-layout dataset (dataset/,
// docs/DATASETS.md). A RecordingChannel sits between a trial and its StepChannel and writes
// every Reset and Step it passes on, from the world's creation: the learning period's babbling
// episodes, the learning episodes and refinement's evaluation episodes, so that replaying the
// actions on a fresh world gives the recorded frames. The agent's learning path is untouched:
// the channel sees what the trial sends and receives, nothing else.
//
// Infos: per frame the world's step counter (infos/world_step) and episode (infos/world_episode);
// per frame of the episodes the agent perceives (all but the learning period's) what it
// perceived, from the telemetry's stand-ins (TrialSpec::perceived, agent/telemetry/
// perceived_frame.h): every learned object's tracker box and centroid (infos/objects/...) and
// the qualitative value of each variable in use (infos/qualitative), their names in the
// episode's attributes `objects` and `qualitative_variables`; per episode the learning
// episode's number, hits and variables in use, as attributes (the learning period's and
// uncounted evaluation episodes have none). Agent recordings carry no ground truth: the agent
// never asks for it (`pong-dataset add-truth` adds it afterwards, by replay).

#include <CLI/CLI.hpp>

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "agent/core/episode_record.h"
#include "agent/experiment/experiment_config.h"
#include "agent/runtime/step_channel.h"
#include "agent/runtime/trial.h"
#include "agent/runtime/trial_recorder.h"
#include "agent/telemetry/perceived_frame.h"
#include "dataset/dataset_writer.h"

namespace bootstrap::cli {

struct DatasetFlags {
  std::string root;                     // --record-dataset DIR; empty = no recording
  std::string dataset_id;               // --dataset-id; empty = pong/bootstrap-<agent>-v0
  std::string observations = "pixels";  // --dataset-observations pixels|packed
  std::string author;                   // --dataset-author
};
void AddDatasetFlags(CLI::App& command, DatasetFlags& flags);

// The writer the flags ask for (nullptr without --record-dataset), for `agent_name`'s episodes
// recorded by `program`.
p2p::Result<std::unique_ptr<pong::dataset::DatasetWriter>> OpenDataset(
    const DatasetFlags& flags, const std::string& agent_name, const std::string& program);

// The origin of a trial's episodes: its world's seed and overrides; `unit` orders trials.
pong::dataset::EpisodeOrigin TrialOrigin(const runtime::TrialSpec& spec, int64_t unit);

class RecordingChannel final : public runtime::StepChannel, public telemetry::FrameSink {
 public:
  // Passes calls on to `inner` and records them in `writer` (both borrowed). The first
  // `skip` episodes are passed on unrecorded: a rerun after a lost server replays those
  // already written.
  RecordingChannel(runtime::StepChannel& inner, pong::dataset::DatasetWriter& writer,
                   pong::dataset::EpisodeOrigin origin, int64_t skip = 0);

  p2p::Status Reset(uint64_t world_id, std::optional<uint64_t> seed,
                    pong::client::Observation& out) override;
  p2p::Status Step(uint64_t world_id, pong::client::Action action,
                   pong::client::Observation& out) override;

  // What the agent perceived at the frame the last Reset or Step brought (TrialSpec::perceived
  // is this channel).
  void Perceived(const telemetry::PerceivedFrame& frame) override;

  // Marks the recorded episode that `record` reports (its number, hits and variables), from
  // the trial's episode callback. A learning episode is the last unseeded one since the
  // previous callback (refinement's evaluation episodes that follow it reset with a seed); an
  // evaluation episode counted as a learning one is the oldest seeded one not yet reported.
  void Tag(const EpisodeRecord& record);
  // The first error writing the dataset, or OK: writing never fails the trial's own calls.
  const p2p::Status& status() const { return status_; }

 private:
  bool recording() const { return episodes_seen_ > skip_; }
  struct Recorded {
    int64_t id;  // in the dataset
    bool seeded;
  };

  runtime::StepChannel& inner_;
  pong::dataset::DatasetWriter& writer_;
  pong::dataset::EpisodeOrigin origin_;
  int64_t skip_;
  int64_t episodes_seen_ = 0;
  std::vector<Recorded> unreported_;  // recorded since the last Tag, in order
  p2p::Status status_;
  // One frame's rows of the infos/objects columns, reused.
  std::vector<int32_t> box_row_;
  std::vector<double> centroid_row_;
  std::vector<uint8_t> tracked_row_;
};

// An experiment's --record-dataset: one dataset of the shard's trials, <root>/<dataset_id>.
// Each unit (trial k of arm a) records into its own part, <root>/parts/trial-<k>-agent-<a>/,
// begun afresh whenever the unit starts (a rerun after a lost server, a unit a killed run left
// unfinished), so no episode is recorded twice; once every unit of the shard is done, Finish
// merges the parts in unit order into the dataset (the parts stay: a later rerun of some units
// merges again). An episode's `unit` is k * arms + a, so `pong-dataset merge` of the shards'
// datasets orders them as one run.
// Thread-safe: the experiment's workers start units at once.
class ExperimentRecording {
 public:
  // nullptr without --record-dataset. `experiment` names the default id
  // (pong/<experiment>-v0); `arms` is the experiment's arm count.
  static p2p::Result<std::unique_ptr<ExperimentRecording>> Open(const DatasetFlags& flags,
                                                                const std::string& experiment,
                                                                int arms);
  // The recorder of unit (trial, arm) (experiment::RunOptions::recorder).
  std::shared_ptr<runtime::TrialRecorder> Unit(int trial, int arm, const runtime::TrialSpec& spec);
  // After the run of `config`'s shard, which ran `units_run` units now: merges every unit's part
  // into <root>/<dataset_id>, replacing the dataset merged before; when no unit ran and that
  // dataset exists, it stands. kFailedPrecondition naming the units without a part (run
  // before without --record-dataset). The dataset's directory.
  p2p::Result<std::string> Finish(const experiment::ExperimentConfig& config, int units_run);

 private:
  ExperimentRecording(std::string root, pong::dataset::DatasetInfo info, int arms)
      : root_(std::move(root)), info_(std::move(info)), arms_(arms) {}
  std::string root_;
  pong::dataset::DatasetInfo info_;
  int arms_;
};

}  // namespace bootstrap::cli
