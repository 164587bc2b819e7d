#pragma once

// summary.json: the statistics of an experiment's rows (paper Fig. 5 and 6) and the paper's
// comparisons, each with Welch's t-test. Computed from the rows alone, in the config's agent
// order and by trial index, so it does not depend on how or in what order the trials ran.

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "agent/experiment/experiment_config.h"
#include "agent/experiment/trial_table.h"

namespace bootstrap::experiment {

// One claim of the paper: agent `better` scores more hits than agent `worse`, measured per
// trial as the mean hits of episodes first_episode..last_episode (1-based, inclusive).
struct Comparison {
  std::string better;
  std::string worse;
  int first_episode = 1;
  int last_episode = 1;
};

// The paper's claims for this experiment, restricted to agents the config has.
//   fig5: full > random, loi > random, loo > random, loi > full, loo > full, loi > loo,
//        each over the last 10 episodes (21-30) and then, when there are more than 10, each
//        over all episodes.
//   fig6-loi (all episodes): "y_r - y_p" and "y_l - y_p" each > every other variable.
//   fig6-tiles (all episodes): qual-derived > tile-derived > tile-surface, and
//        qual-derived > tile-surface.
std::vector<Comparison> PaperComparisons(const ExperimentConfig& config);

// The summary of `rows` (each trial of each agent complete: episodes 1..config.episodes).
// Fields: experiment, trials (planned), trials_included, episodes, seed, world_config,
// world_overrides, agent_order, agents.<name>.{kind, variable, trials, mean_hits, ci95_low,
// ci95_high (one per episode), mean_hits_all_episodes, ci95_all_episodes [low, high],
// trials_reaching_cap, mean_steps, mean_variables_last_episode}, comparisons[] (claim,
// better, worse, episodes [first, last], mean_better, mean_worse, n_better, n_worse, t, df,
// p_two_sided, p_one_sided, significant = p_one_sided < 0.05, and paired: {t, df,
// p_one_sided, significant} of the paired t-test over trials, as the agents of a trial share
// its seeds; null when the two agents' trials differ), and shard when the config is one shard
// of several.
nlohmann::json BuildSummary(const ExperimentConfig& config, const std::vector<TrialRow>& rows);

}  // namespace bootstrap::experiment
