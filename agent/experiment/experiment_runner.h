#pragma once

// Running an experiment: schedules its (trial, agent) units over worker threads, persists each
// finished unit atomically, resumes a killed run, and writes trials.csv, summary.json and the
// plots. Merging shards run on several machines into one result.
//
// Output directory layout (DIR = --out):
//   DIR/experiment.json   the manifest: ManifestJson(config) + "shard"; a restart with other
//                         arguments is refused
//   DIR/units/trial-<k>-agent-<a>.csv
//                         one finished unit (trial k of agent index a), written atomically
//                         (temp + fsync + rename): present = complete
//   DIR/trials.csv        all units' rows, by trial then agent order
//   DIR/summary.json      analysis::BuildSummary of those rows
//   DIR/*.png, DIR/plots/ the figures (agent/analysis/plots.h)
// Because the final files are always rebuilt from the unit files, a killed and restarted run
// ends with exactly the summary.json of an uninterrupted one, whatever --jobs.
//
// The trial runner is injected: the CLI wires a runtime::InterleavedTrialWorker (K trials
// interleaved on one client) per worker thread; tests inject deterministic fakes.

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <vector>

#include <nlohmann/json.hpp>

#include "agent/experiment/experiment_config.h"
#include "agent/runtime/trial.h"
#include "agent/runtime/trial_worker.h"
#include "pong/common/status.h"

namespace bootstrap::experiment {

using runtime::TrialFunction;

// Builds worker `worker`'s trial runner (0 <= worker < jobs): e.g. an
// runtime::InterleavedTrialWorker around its own client, or runtime::MakeSequentialWorker over
// a test's fake TrialFunction. Called once per worker, on that worker's thread. The trials
// must be pure functions of their specs for the results to be reproducible.
using WorkerFactory = std::function<p2p::Result<std::unique_ptr<runtime::TrialWorker>>(int worker)>;

// A run's progress as it goes, for a metrics endpoint (bootstrap-agent experiment --metrics):
// read from any thread while the run updates them.
struct RunCounters {
  std::atomic<int64_t> units_total{0};  // of this shard, set when the run starts
  std::atomic<int64_t> units_done{0};   // finished, those of an earlier run included
  std::atomic<int64_t> steps{0};        // world steps of the learning episodes run now
  std::atomic<int64_t> reruns{0};       // trials rerun after a lost server (as workers end)
};

struct RunOptions {
  int jobs = 1;                     // worker threads, >= 1
  bool progress = true;             // the progress bar on stderr
  bool plots = true;                // draw the PNGs with gnuplot at the end
  RunCounters* counters = nullptr;  // updated when set (borrowed)
  // Where every trial publishes what it perceives (--telemetry), on its world's topic and on
  // "trial/<k>/agent/<a>/"; null = none. Borrowed; it changes no result.
  telemetry::TelemetryPublisher* telemetry = nullptr;
  // Records the trials (--record-dataset): called as each unit starts, with its trial, its
  // arm's index and its spec, for the unit's recorder (runtime::TrialRecorder), or empty. It
  // changes no result.
  std::function<std::shared_ptr<runtime::TrialRecorder>(int trial, int arm,
                                                        const runtime::TrialSpec& spec)>
      recorder;
};

// What a run did.
// The implicit default constructor is noexcept, as nlohmann::json's is; that one delegates to a
// constructor whose throw a null value never reaches, which clang-tidy 14 does not tell apart.
// NOLINTNEXTLINE(bugprone-exception-escape)
struct RunReport {
  int units_total = 0;    // (trial, agent) units of this shard
  int units_skipped = 0;  // already finished by an earlier run
  int units_run = 0;      // run now
  int reruns = 0;         // trials rerun from their seeds after their server was lost
  int64_t steps = 0;      // world steps taken now (a rerun trial's steps count again)
  double seconds = 0;     // wall time of the units run now
  nlohmann::json summary;
  std::vector<std::filesystem::path> plots;  // PNGs written
};

// Runs (or resumes) `config` into `out_dir`. Errors: a bad config or jobs (kInvalidArgument);
// `out_dir` holding a different experiment (kFailedPrecondition, naming the differing
// arguments); a unit file that is not a complete result of its unit (kDataLoss, naming it); a
// failed trial (its status, after the running trials finish; finished units are kept, so the
// same command resumes). A trial that lost its server is not failed: its worker reruns it
// (runtime::TrialWorker), and only a loss no server recovered from within the workers' wait
// fails it. The workers' lines about lost servers, waits and reruns go to stderr (through the
// progress bar when it is drawn). A failing gnuplot is not an error: it is reported on stderr
// and RunReport::plots stays empty.
p2p::Result<RunReport> RunExperiment(const ExperimentConfig& config,
                                     const std::filesystem::path& out_dir,
                                     const WorkerFactory& make_worker, const RunOptions& options);

// Combines the shards in `shard_dirs` (each a finished `--shard i/n` run with the same
// arguments, together covering every i in 0..n-1 exactly once) into `out_dir`, which becomes
// the same as one unsharded run (same trials.csv and summary.json), resumable and mergeable.
// Errors name the offending directory: different arguments, a missing or repeated shard, an
// incomplete shard (rerun its command to finish it).
p2p::Result<RunReport> MergeShards(const std::vector<std::filesystem::path>& shard_dirs,
                                   const std::filesystem::path& out_dir, const RunOptions& options);

}  // namespace bootstrap::experiment
