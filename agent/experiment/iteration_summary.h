#pragma once

// summary.json's "iteration" rows (experiment iteration, docs/experiments.md): per change of
// the world, per role (iterating, one-shot, scratch), what representation iteration did and
// what it bought, from the trials' rows and their events (events.jsonl):
//
// - mean hits per episode before the change (episodes 1 .. change - 1) and after it
//   (change .. last), each the mean over trials of the trial's mean, with its 95% interval;
// - episodes until the return recovers: per trial, the first episode e >= change whose return,
//   averaged over e, e + 1, e + 2, reaches the trial's mean return over the 5 episodes before
//   the change; reported as e - change (0: no drop) over the trials that recover, with how
//   many do;
// - frames until the change is noticed (the first notice after the change, reset frames
//   included), over the trials that notice it, with how many do and how many noticed a change
//   before there was one;
// - bootstraps per trial, and the derived variables kept and added by the first bootstrap
//   after the change (means over the trials that bootstrapped).

#include <vector>

#include <nlohmann/json.hpp>

#include "agent/analysis/trial_table.h"
#include "agent/experiment/experiment_config.h"

namespace bootstrap::experiment {

// The rows for `config` (kind kIteration) from `rows` (trials.csv) and `events` (a JSON array
// of events.jsonl's lines); empty for other kinds.
nlohmann::json IterationRows(const ExperimentConfig& config,
                             const std::vector<analysis::TrialRow>& rows,
                             const nlohmann::json& events);

}  // namespace bootstrap::experiment
