#include "agent/learning/refinement.h"

#include <vector>

#include "agent/learning/episode.h"
#include "common/check.h"
#include "common/rng.h"

namespace bootstrap::learning {
namespace {

// Mean hits of `episodes` greedy episodes with the agent's current enabled set, on the
// common evaluation episodes.
p2p::Result<double> Evaluate(Environment& env, QualitativeAgent& agent, int episodes,
                             uint64_t evaluation_seed) {
  int hits = 0;
  for (int e = 0; e < episodes; ++e) {
    auto stats = RunEpisode(
        env, agent, p2p::DeriveSeed(evaluation_seed, "evaluation", static_cast<uint64_t>(e)));
    if (!stats.ok()) return stats.status();
    hits += stats->hits;
  }
  return static_cast<double>(hits) / episodes;
}

}  // namespace

p2p::Status RefinementConfig::Validate() const {
  if (threshold_hits < 1) return p2p::InvalidArgument("refinement threshold must be >= 1");
  if (evaluation_episodes < 1) {
    return p2p::InvalidArgument("refinement evaluation episodes must be >= 1");
  }
  return p2p::Status::Ok();
}

std::string RefinementMethodName(RefinementMethod method) {
  return method == RefinementMethod::kLeaveOneIn ? "loi" : "loo";
}

p2p::Result<RefinementReport> Refine(Environment& env, QualitativeAgent& agent,
                                     RefinementMethod method, const RefinementConfig& config,
                                     uint64_t evaluation_seed) {
  if (auto s = config.Validate(); !s.ok()) return s;
  std::vector<int> candidates;
  for (int v = 0; v < agent.num_variables(); ++v) {
    if (agent.enabled(v)) candidates.push_back(v);
  }
  const bool was_learning = agent.learning();
  agent.set_learning(false);
  RefinementReport report;
  report.method = method;
  std::vector<int> kept;
  std::vector<int> removed;
  for (int f : candidates) {
    if (method == RefinementMethod::kLeaveOneIn) {
      const int only[] = {f};
      agent.EnableOnly(only);
    } else {
      agent.EnableOnly(candidates);
      for (int r : removed) agent.set_enabled(r, false);
      agent.set_enabled(f, false);
    }
    auto mean = Evaluate(env, agent, config.evaluation_episodes, evaluation_seed);
    report.evaluation_episodes += config.evaluation_episodes;
    if (!mean.ok()) {
      agent.EnableOnly(candidates);
      agent.set_learning(was_learning);
      return mean.status();
    }
    const bool reaches = *mean >= config.threshold_hits;
    const bool keep = method == RefinementMethod::kLeaveOneIn ? reaches : !reaches;
    (keep ? kept : removed).push_back(f);
    report.contributions.push_back({agent.derived().names()[static_cast<size_t>(f)], *mean, keep});
  }
  if (kept.empty()) {
    kept = candidates;
    report.kept_all_fallback = true;
    for (auto& c : report.contributions) c.kept = true;
  }
  agent.EnableOnly(kept);
  agent.set_learning(was_learning);
  for (int v : kept) report.kept.push_back(agent.derived().names()[static_cast<size_t>(v)]);
  return report;
}

}  // namespace bootstrap::learning
