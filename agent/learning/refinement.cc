#include "agent/learning/refinement.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "agent/learning/episode.h"
#include "agent/learning/qualitative.h"
#include "pong/common/check.h"
#include "pong/common/rng.h"

namespace bootstrap::learning {
namespace {

// No qualitative value (the derived variable is NaN).
constexpr uint8_t kNoQual = kNumQuals;

// Plays the agent and, when recording, keeps every step's qualitative value of every derived
// variable (enabled or not), for the redundancy rule.
class RecordingAgent final : public Agent {
 public:
  RecordingAgent(QualitativeAgent& agent, bool recording) : agent_(agent), recording_(recording) {}

  Action BeginEpisode(std::span<const double> surface) override {
    const Action a = agent_.BeginEpisode(surface);
    Record();
    return a;
  }
  std::optional<Action> Step(double reward, std::span<const double> surface,
                             EpisodeEnd end) override {
    const std::optional<Action> a = agent_.Step(reward, surface, end);
    Record();
    return a;
  }
  void set_learning(bool learning) override { agent_.set_learning(learning); }
  bool learning() const override { return agent_.learning(); }
  std::vector<std::string> VariablesInUse() const override { return agent_.VariablesInUse(); }

  // Step-major: steps() x num_variables values.
  const std::vector<uint8_t>& quals() const { return quals_; }
  size_t steps() const { return quals_.size() / static_cast<size_t>(agent_.num_variables()); }

 private:
  void Record() {
    if (!recording_) return;
    const double tolerance = agent_.qualitative_config().tolerance;
    for (double v : agent_.derived().values()) {
      quals_.push_back(std::isnan(v) ? kNoQual : static_cast<uint8_t>(Qualify(v, tolerance)));
    }
  }

  QualitativeAgent& agent_;
  bool recording_;
  std::vector<uint8_t> quals_;
};

// Mean hits of `episodes` greedy episodes with the agent's current enabled set, on the
// common evaluation episodes; each episode is added to `report`.
p2p::Result<double> Evaluate(Environment& env, RecordingAgent& agent, int episodes,
                             uint64_t evaluation_seed, RefinementReport& report) {
  int hits = 0;
  for (int e = 0; e < episodes; ++e) {
    std::vector<std::string> variables = agent.VariablesInUse();
    auto stats = RunEpisode(
        env, agent, p2p::DeriveSeed(evaluation_seed, "evaluation", static_cast<uint64_t>(e)));
    if (!stats.ok()) return stats.status();
    hits += stats->hits;
    report.evaluations.push_back({*stats, std::move(variables)});
  }
  return static_cast<double>(hits) / episodes;
}

// Share of the recorded steps on which variables a and b have the same qualitative value.
double Agreement(const RecordingAgent& recorder, int num_variables, int a, int b) {
  const size_t steps = recorder.steps();
  const auto n = static_cast<size_t>(num_variables);
  if (steps == 0) return 0;
  size_t agree = 0;
  for (size_t t = 0; t < steps; ++t) {
    const uint8_t qa = recorder.quals()[t * n + static_cast<size_t>(a)];
    const uint8_t qb = recorder.quals()[t * n + static_cast<size_t>(b)];
    if (qa != kNoQual && qa == qb) ++agree;
  }
  return static_cast<double>(agree) / static_cast<double>(steps);
}

}  // namespace

p2p::Status RefinementConfig::Validate() const {
  if (threshold_hits < 1) return p2p::InvalidArgument("refinement threshold must be >= 1");
  if (evaluation_episodes < 1) {
    return p2p::InvalidArgument("refinement evaluation episodes must be >= 1");
  }
  if (!(redundancy_share >= 0 && redundancy_share <= 1)) {
    return p2p::InvalidArgument("refinement redundancy share must be in [0, 1] (0 = off)");
  }
  return p2p::Status::Ok();
}

p2p::Result<RefinementReport> RefineFrom(Environment& env, QualitativeAgent& agent,
                                         std::span<const int> base, const RefinementConfig& config,
                                         uint64_t evaluation_seed) {
  if (auto s = config.Validate(); !s.ok()) return s;
  P2P_CHECK(!base.empty());
  std::vector<int> enabled, candidates;
  for (int v = 0; v < agent.num_variables(); ++v) {
    if (!agent.enabled(v)) continue;
    enabled.push_back(v);
    if (std::find(base.begin(), base.end(), v) == base.end()) candidates.push_back(v);
  }
  for (int b : base) P2P_CHECK(b >= 0 && b < agent.num_variables() && agent.enabled(b));
  const bool was_learning = agent.learning();
  agent.set_learning(false);
  RefinementReport report;
  report.method = RefinementMethod::kLeaveOneIn;
  for (int b : base) report.base.push_back(agent.derived().names()[static_cast<size_t>(b)]);
  RecordingAgent recorder(agent, false);
  auto fail = [&](const p2p::Status& status) {
    agent.EnableOnly(enabled);
    agent.set_learning(was_learning);
    return status;
  };
  agent.EnableOnly(base);
  auto base_mean = Evaluate(env, recorder, config.evaluation_episodes, evaluation_seed, report);
  report.evaluation_episodes += config.evaluation_episodes;
  if (!base_mean.ok()) return fail(base_mean.status());
  report.base_mean_hits = *base_mean;
  std::vector<int> kept(base.begin(), base.end());
  if (*base_mean < config.threshold_hits) {
    std::vector<int> with(base.begin(), base.end());
    with.push_back(0);
    for (int f : candidates) {
      with.back() = f;
      agent.EnableOnly(with);
      auto mean = Evaluate(env, recorder, config.evaluation_episodes, evaluation_seed, report);
      report.evaluation_episodes += config.evaluation_episodes;
      if (!mean.ok()) return fail(mean.status());
      const bool admit = *mean >= config.threshold_hits;
      if (admit) kept.push_back(f);
      report.contributions.push_back(
          {agent.derived().names()[static_cast<size_t>(f)], *mean, admit});
    }
  }
  std::sort(kept.begin(), kept.end());
  agent.EnableOnly(kept);
  if (config.reset_weights) agent.learner().ResetWeights();
  agent.set_learning(was_learning);
  for (int v : kept) report.kept.push_back(agent.derived().names()[static_cast<size_t>(v)]);
  return report;
}

std::vector<EpisodeRecord> EvaluationRecords(const RefinementReport& report, int after_episode,
                                             int room) {
  std::vector<EpisodeRecord> records;
  for (const EvaluationEpisode& e : report.evaluations) {
    if (static_cast<int>(records.size()) >= room) break;
    records.push_back({e.stats, after_episode + 1 + static_cast<int>(records.size()), e.variables});
  }
  return records;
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
  RecordingAgent recorder(agent, config.redundancy_share > 0);
  std::vector<int> kept;
  std::vector<int> removed;
  for (int f : candidates) {
    if (method == RefinementMethod::kLeaveOneIn) {
      const int only[] = {f};
      agent.EnableOnly(only);
    } else {
      agent.EnableOnly(candidates);
      if (config.leave_one_out_baseline == LeaveOneOutBaseline::kRefined) {
        for (int r : removed) agent.set_enabled(r, false);
      }
      agent.set_enabled(f, false);
    }
    auto mean = Evaluate(env, recorder, config.evaluation_episodes, evaluation_seed, report);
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
  if (config.redundancy_share > 0) {
    std::vector<int> distinct;
    for (int v : kept) {
      bool redundant = false;
      for (int u : distinct) {
        if (Agreement(recorder, agent.num_variables(), v, u) >= config.redundancy_share) {
          redundant = true;
          break;
        }
      }
      if (redundant) {
        const std::string& name = agent.derived().names()[static_cast<size_t>(v)];
        report.redundant.push_back(name);
        for (auto& c : report.contributions) {
          if (c.variable == name) c.kept = false;
        }
      } else {
        distinct.push_back(v);
      }
    }
    kept = std::move(distinct);
  }
  agent.EnableOnly(kept);
  if (config.reset_weights) agent.learner().ResetWeights();
  agent.set_learning(was_learning);
  for (int v : kept) report.kept.push_back(agent.derived().names()[static_cast<size_t>(v)]);
  return report;
}

}  // namespace bootstrap::learning
