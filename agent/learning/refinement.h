#pragma once

// Representation refinement (paper section II.E, Fig. 4): once a learning episode reaches the
// reward threshold, the agent halts training, measures each enabled variable's effective
// policy contribution with greedy evaluation episodes (no learning), removes variables, and
// training continues on the refined set. Refinement happens at most once per trial.
//
// Performance is measured, as the threshold is, in hits per episode (mean over
// RefinementConfig::evaluation_episodes greedy episodes). The exact rules:
//
// - Leave-one-in: for each enabled variable f, independently, enable f alone;
//   contribution(f) = mean hits. f is kept iff contribution(f) >= threshold ("the enabled
//   weights encode a good policy": the policy with f alone still reaches the threshold that
//   triggered refinement), otherwise removed. Fig. 4 writes "remove if contribution <=
//   threshold"; we follow the text's "remains the same", so reaching the threshold exactly
//   keeps f.
// - Leave-one-out: for each enabled variable f in variable order, disable f together with
//   the variables already removed; contribution(f) = mean hits without them. If the policy
//   still reaches the threshold (contribution(f) >= threshold: "remains the same") f is
//   removed, otherwise it is kept (re-enabled). Evaluating against the already-refined set,
//   as Fig. 4's loop that removes from F as it goes, keeps one of two redundant variables
//   (y_l - y_p and y_r - y_p, equal since the paddles move together) instead of removing
//   both. With LeaveOneOutBaseline::kFull each f is instead disabled from the full set alone
//   (the paper's text: "disables the weights associated with the qualitative variable under
//   consideration"), so two redundant variables may both be removed.
// - If a method would remove every variable, none is removed (the refined set would be
//   empty, i.e. a constant policy); RefinementReport::kept_all_fallback records this.
//
// - Redundant variables (RefinementConfig::redundancy_share > 0): after the method, a kept
//   variable whose qualitative value ([-]/[0]/[+]) equals that of an earlier kept variable on
//   at least redundancy_share of the steps of every evaluation episode run (a NaN value agrees
//   with nothing) is removed too; the first kept variable always stays.
//
// - Leave-one-in from a kept set (RefineFrom, representation iteration: docs/agent.md section
//   12): the set B a refinement kept before the world changed, as far as its variables
//   persist, is evaluated alone first. If it still reaches the threshold it is the refined
//   set and nothing else is evaluated (what held still holds). Otherwise every other enabled
//   variable f is evaluated with B, B + {f}, and admitted if that reaches the threshold; the
//   refined set is B and the admitted variables (B alone when none is: what held is not
//   thrown away for variables that did not help it). The redundancy rule does not apply.
//
// By default weights are not changed by refinement, only the enabled set is
// (RefinementConfig::reset_weights sets them to 0 after it). The evaluation episodes are not
// learning episodes; by default they are not counted in per-episode results either
// (RefinementConfig::evaluation_counts_as_episodes: runtime/trial.h records them as episodes).

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "agent/core/episode_record.h"
#include "agent/learning/environment.h"
#include "agent/learning/qualitative_agent.h"
#include "pong/common/status.h"

namespace bootstrap::learning {

enum class RefinementMethod { kLeaveOneIn, kLeaveOneOut };

// The set leave-one-out disables each variable from: the set refined so far (default) or the
// full set.
enum class LeaveOneOutBaseline { kRefined, kFull };

// Performance is compared on common episodes: evaluation episode k (k = 0 .. E-1) of every
// variable starts from a world reset with seed DeriveSeed(evaluation_seed, "evaluation", k),
// so two policies that act alike score alike. The learning episodes after refinement go on
// from the world as the last evaluation episode left it.
struct RefinementConfig {
  // Hits in one learning episode that trigger refinement, and the bar a contribution must
  // reach (paper: 5), >= 1.
  int threshold_hits = 5;
  // Greedy evaluation episodes per variable evaluated, >= 1. Each can last up to the step
  // cap, so this multiplies refinement's cost (10 variables x 3 x up to 1000 steps).
  int evaluation_episodes = 3;
  // Leave-one-out only: disable each variable from the set refined so far (default) or from
  // the full set (rules above).
  LeaveOneOutBaseline leave_one_out_baseline = LeaveOneOutBaseline::kRefined;
  // Whether the evaluation episodes take places in the trial's plotted episodes (the paper
  // omits them; default no). Read by runtime::RunTrial: each evaluation episode then becomes an
  // episode record, and a trial of N episodes plays that many fewer learning episodes.
  bool evaluation_counts_as_episodes = false;
  // Set every weight to 0 after refinement, so the refined set learns from scratch (default:
  // the weights learned so far are kept).
  bool reset_weights = false;
  // Drop redundant variables (rules above) agreeing on at least this share of evaluation
  // steps; 0 = off (default), else in (0, 1].
  double redundancy_share = 0;

  p2p::Status Validate() const;
  friend bool operator==(const RefinementConfig&, const RefinementConfig&) = default;
};

// One evaluated variable.
struct VariableContribution {
  std::string variable;
  // Mean hits per evaluation episode: with the variable alone (leave-one-in) or without it
  // and the variables removed before it (leave-one-out).
  double mean_hits = 0;
  bool kept = false;

  friend bool operator==(const VariableContribution&, const VariableContribution&) = default;
};

// One evaluation episode: what it achieved, with the variables enabled.
struct EvaluationEpisode {
  EpisodeStats stats;
  std::vector<std::string> variables;

  friend bool operator==(const EvaluationEpisode&, const EvaluationEpisode&) = default;
};

struct RefinementReport {
  RefinementMethod method = RefinementMethod::kLeaveOneIn;
  // The enabled variables, in order; with RefineFrom the variables evaluated with the kept
  // set (mean hits with it), in order.
  std::vector<VariableContribution> contributions;
  std::vector<std::string> kept;               // the refined set, in order
  int evaluation_episodes = 0;                 // episodes spent evaluating
  std::vector<EvaluationEpisode> evaluations;  // each of them, in order
  bool kept_all_fallback = false;              // every variable would have been removed
  std::vector<std::string> redundant;          // kept by the method, dropped as redundant
  // RefineFrom only: the kept set it started from, in order, and its mean hits alone.
  std::vector<std::string> base;
  double base_mean_hits = 0;

  friend bool operator==(const RefinementReport&, const RefinementReport&) = default;
};

// Whether a learning episode with `episode_hits` hits triggers refinement.
inline bool ShouldRefine(int episode_hits, bool already_refined, const RefinementConfig& config) {
  return !already_refined && episode_hits >= config.threshold_hits;
}

// Refines `agent`'s enabled variables by `method` (rules above), running its evaluation
// episodes in `env` from worlds reseeded under `evaluation_seed`. On return the agent's
// enabled set is the refined set and learning is as it was. Environment errors abort
// refinement (the agent's enabled set is then restored).
p2p::Result<RefinementReport> Refine(Environment& env, QualitativeAgent& agent,
                                     RefinementMethod method, const RefinementConfig& config,
                                     uint64_t evaluation_seed);

// Leave-one-in from the kept set `base` (indices of enabled variables, at least one, CHECKed;
// rules above), otherwise as Refine with kLeaveOneIn.
p2p::Result<RefinementReport> RefineFrom(Environment& env, QualitativeAgent& agent,
                                         std::span<const int> base, const RefinementConfig& config,
                                         uint64_t evaluation_seed);

// The report's evaluation episodes as episode records numbered after_episode + 1, ..., at
// most `room` of them (the places left in the trial): how a trial counts them when
// RefinementConfig::evaluation_counts_as_episodes is set.
std::vector<EpisodeRecord> EvaluationRecords(const RefinementReport& report, int after_episode,
                                             int room);

// "loi" or "loo".
std::string RefinementMethodName(RefinementMethod method);

}  // namespace bootstrap::learning
