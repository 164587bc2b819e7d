#pragma once

// TrialWorker: what runs an experiment job's trials. The experiment runner (agent/experiment)
// hands a worker its trials one at a time through a NextTrial callback; the worker runs them,
// one after another (SequentialWorker, over any TrialFunction) or several at once on one
// connection (InterleavedTrialWorker, interleaved_trial_worker.h), and hands each result to
// its task's `finish` as soon as that trial ends. A worker whose server is lost reruns the
// trials it had in flight there from their specs, once a server answers again
// (InterleavedTrialWorker over a ServerFailover, server_failover.h), so `finish` only ever gets
// a complete result or an error that a rerun would not cure. A worker lives on one thread.

#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "agent/runtime/server_failover.h"
#include "agent/runtime/trial.h"
#include "pong/common/status.h"

namespace bootstrap::runtime {

// One trial to run and where its result goes (called once, on the worker's thread).
struct TrialTask {
  TrialSpec spec;
  std::function<void(p2p::Result<TrialResult> result)> finish;
  // The trial as a person knows it, for log lines: e.g. "trial 3 of agent 'full'".
  std::string name;
};

// The next trial, or nullopt when there are none left (or the run is stopping).
using NextTrial = std::function<std::optional<TrialTask>()>;

// Runs one trial (RunTrial without the client, or a test's fake).
using TrialFunction = std::function<p2p::Result<TrialResult>(const TrialSpec& spec,
                                                             const EpisodeCallback& on_episode)>;

class TrialWorker {
 public:
  virtual ~TrialWorker() = default;
  // Runs trials from `next` until it returns nullopt, then returns once every trial it started
  // has finished. `on_episode` is called after each learning episode of every trial (again
  // for a rerun trial's episodes); `log` gets one line per loss of the server, wait for one
  // and rerun (may be empty).
  virtual void Run(const NextTrial& next, const EpisodeCallback& on_episode,
                   const ServerLog& log) = 0;
  // Trials rerun from their specs after a loss of the server, so far.
  virtual int reruns() const = 0;
};

// Runs `trial` on each task in turn, one at a time; it never reruns one.
std::unique_ptr<TrialWorker> MakeSequentialWorker(TrialFunction trial);

}  // namespace bootstrap::runtime
