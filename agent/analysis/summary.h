#pragma once

// summary.json: the statistics of an experiment's rows (paper Fig. 5 and 6) and the
// comparisons between its agents, each with Welch's and the paired t-test. Computed from the
// rows alone, in the spec's agent order and by trial index, so it does not depend on how or in
// what order the trials ran. Which experiment it is, and which comparisons it makes, is the
// caller's (agent/experiment gives the paper's).

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "agent/analysis/trial_table.h"

namespace bootstrap::analysis {

// One claim: agent `better` scores more hits than agent `worse`, measured per trial as the
// mean hits of episodes first_episode..last_episode (1-based, inclusive).
struct Comparison {
  std::string better;
  std::string worse;
  int first_episode = 1;
  int last_episode = 1;
};

// One agent as summary.json reports it.
struct SummaryAgent {
  std::string name;      // the rows' TrialRow::agent; unique in the summary
  std::string kind;      // what the agent is, e.g. "loi"; recorded as given
  std::string variable;  // the single variable it learns over, or empty; recorded as given
};

// What summary.json says about the experiment besides the statistics of its rows.
struct SummarySpec {
  std::string experiment;       // its name, e.g. "fig5"
  int trials = 0;               // trials per agent planned (the rows may hold fewer: a shard)
  int episodes = 1;             // episodes per trial, >= 1
  uint64_t seed = 0;            // the root seed
  std::string seed_derivation;  // how the trials' seeds derive from it, in words
  nlohmann::json world_config = nlohmann::json::object();     // the effective world config
  nlohmann::json world_overrides = nlohmann::json::object();  // what the experiment set
  std::vector<SummaryAgent> agents;                           // in the order to report them
  std::vector<Comparison> comparisons;  // between agents of `agents`, episodes in 1..episodes
  std::string shard;                    // "i/n" when the rows are one shard of several, else ""
};

// The summary of `rows`, each of an agent of spec.agents, each trial of each agent complete
// (episodes 1..spec.episodes; broken, these abort as bugs). Fields: experiment, trials
// (planned), trials_included, episodes, seed, seed_derivation, world_config, world_overrides,
// agent_order, agents.<name>.{kind, variable, trials, mean_hits, ci95_low, ci95_high (one per
// episode), mean_hits_all_episodes, ci95_all_episodes [low, high], trials_reaching_cap,
// mean_steps, mean_variables_last_episode}, comparisons[] (claim, better, worse, episodes
// [first, last], metric, mean_better, mean_worse, n_better, n_worse, t, df, p_two_sided,
// p_one_sided, significant = p_one_sided < 0.05, and paired: {t, df, p_one_sided, significant}
// of the paired t-test over trials, as the agents of a trial share its seeds; null when the two
// agents' trials differ), and shard when spec.shard is set.
nlohmann::json BuildSummary(const SummarySpec& spec, const std::vector<TrialRow>& rows);

}  // namespace bootstrap::analysis
