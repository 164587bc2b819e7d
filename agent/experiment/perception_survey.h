#pragma once

// The perception survey of an experiment with world variants (robustness): Table I as the
// agent perceived it in each trial of each setting. Trial k of every agent of a setting learns
// perception on the same world with the same babbling (the seeds of MakeTrialSpec and
// runtime::RunTrial), so one learning period per (setting, trial), run again here with those
// seeds, finds exactly the objects and percepts those trials used.
//
// Layout in the experiment's directory:
//   DIR/perception/trial-<k>-setting-<s>.json   one (trial, setting), written atomically
//   DIR/perception.json                         all of them, by setting then trial
// Each record: setting, trial, error (why perception failed, or ""), objects [{name, static
// {percept: mean value}, dynamic [percepts]}], surface_variables.

#include <filesystem>
#include <functional>
#include <vector>

#include <nlohmann/json.hpp>

#include "agent/experiment/experiment_config.h"
#include "agent/perception/learned_perceiver.h"
#include "agent/runtime/server_failover.h"
#include "pong/client/client.h"
#include "pong/common/status.h"

namespace bootstrap::experiment {

// Table I as `p` perceives it: {"objects": [{name, static: {percept: value}, dynamic:
// [percept]}], "surface_variables": [...]}, as each survey record and `perceive --json` hold it.
nlohmann::json PerceivedTableJson(const perception::LearnedPerceiver& p);

// Connects worker `worker`'s client (0 <= worker < jobs), e.g. to one of several servers, with
// the wait for a server after a loss of the run's trials (runtime::ServerFailover).
using ConnectFunction = std::function<p2p::Result<runtime::ServerFailover>(int worker)>;

// Records Table I of every (trial of the config's shard, setting of Settings(config)) not yet
// in `out_dir`, over `jobs` clients. A failed learning period is a record with its error,
// not a failure. A record whose server is lost is surveyed again from its seeds once a server
// answers (runtime::RunWithFailover, its lines on `log`, which may be empty); a server that
// does not come back, or another error of the server, fails the survey.
p2p::Status SurveyPerception(const ExperimentConfig& config, const std::filesystem::path& out_dir,
                             const ConnectFunction& connect, int jobs,
                             const runtime::ServerLog& log = {});

// Copies the survey records of the shard directories into `out_dir` (a merge of them).
p2p::Status CopySurvey(const std::vector<std::filesystem::path>& shard_dirs,
                       const std::filesystem::path& out_dir);

// Writes DIR/perception.json from the records of the config's shard and returns, per setting
// (by name), its summary: trials surveyed, trials in which perception failed, trials finding
// 3 objects, the count of trials per number of objects, and the surface-variable sets found
// with their trial counts (most frequent first, ties by name). kDataLoss on a missing or
// foreign record.
p2p::Result<nlohmann::json> SummarizeSurvey(const ExperimentConfig& config,
                                            const std::filesystem::path& out_dir);

}  // namespace bootstrap::experiment
