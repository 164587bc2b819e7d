#include "agent/analysis/summary.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>

#include <fmt/format.h>

#include "agent/analysis/statistics.h"
#include "pong/common/check.h"

namespace bootstrap::analysis {
namespace {

constexpr double kSignificance = 0.05;

// Per trial of one agent: its rows by episode (index episode - 1).
using TrialsOfAgent = std::map<int, std::vector<const TrialRow*>>;

std::map<std::string, TrialsOfAgent> GroupRows(const SummarySpec& spec,
                                               const std::vector<TrialRow>& rows) {
  std::map<std::string, TrialsOfAgent> groups;
  for (const SummaryAgent& agent : spec.agents) groups[agent.name];
  for (const TrialRow& row : rows) {
    auto it = groups.find(row.agent);
    P2P_CHECK_MSG(it != groups.end(), row.agent.c_str());
    const int episode = row.record.episode;
    P2P_CHECK(episode >= 1 && episode <= spec.episodes);
    auto& episodes = it->second[row.trial];
    episodes.resize(static_cast<size_t>(spec.episodes), nullptr);
    episodes[static_cast<size_t>(episode - 1)] = &row;
  }
  for (const auto& [name, trials] : groups) {
    for (const auto& [trial, episodes] : trials) {
      for (const TrialRow* r : episodes) {
        P2P_CHECK_MSG(r != nullptr, fmt::format("{} trial {} incomplete", name, trial).c_str());
      }
    }
  }
  return groups;
}

// Per-trial mean hits over episodes [first, last], in trial order.
std::vector<double> WindowMeans(const TrialsOfAgent& trials, int first, int last) {
  std::vector<double> means;
  for (const auto& [trial, episodes] : trials) {
    double sum = 0;
    for (int e = first; e <= last; ++e) sum += episodes[static_cast<size_t>(e - 1)]->record.hits;
    means.push_back(sum / (last - first + 1));
  }
  return means;
}

// JSON has no infinities: a degenerate test's infinite t is written as null.
nlohmann::json Finite(double v) { return std::isfinite(v) ? nlohmann::json(v) : nullptr; }

}  // namespace

nlohmann::json BuildSummary(const SummarySpec& spec, const std::vector<TrialRow>& rows) {
  const auto groups = GroupRows(spec, rows);

  nlohmann::json agents = nlohmann::json::object();
  nlohmann::json order = nlohmann::json::array();
  std::map<int, bool> all_trials;
  for (const SummaryAgent& agent : spec.agents) {
    const TrialsOfAgent& trials = groups.at(agent.name);
    order.push_back(agent.name);
    nlohmann::json mean = nlohmann::json::array();
    nlohmann::json low = nlohmann::json::array();
    nlohmann::json high = nlohmann::json::array();
    std::vector<double> values;
    for (int e = 1; e <= spec.episodes; ++e) {
      values.clear();
      for (const auto& [trial, episodes] : trials) {
        values.push_back(episodes[static_cast<size_t>(e - 1)]->record.hits);
      }
      const SampleStats s = Describe(values);
      const Interval ci = MeanConfidenceInterval(s);
      mean.push_back(s.mean);
      low.push_back(ci.low);
      high.push_back(ci.high);
    }
    int reaching_cap = 0;
    double steps = 0;
    double last_variables = 0;
    for (const auto& [trial, episodes] : trials) {
      all_trials[trial] = true;
      reaching_cap += std::any_of(episodes.begin(), episodes.end(),
                                  [](const TrialRow* r) { return r->record.reached_cap; });
      for (const TrialRow* r : episodes) steps += r->record.steps;
      last_variables += static_cast<double>(episodes.back()->record.variables.size());
    }
    const int n = static_cast<int>(trials.size());
    const SampleStats overall = Describe(WindowMeans(trials, 1, spec.episodes));
    const Interval overall_ci = MeanConfidenceInterval(overall);
    agents[agent.name] = {
        {"kind", agent.kind},
        {"variable", agent.variable},
        {"trials", n},
        {"mean_hits", mean},
        {"ci95_low", low},
        {"ci95_high", high},
        {"mean_hits_all_episodes", overall.mean},
        {"ci95_all_episodes", {overall_ci.low, overall_ci.high}},
        {"trials_reaching_cap", reaching_cap},
        {"mean_steps", n > 0 ? steps / (static_cast<double>(n) * spec.episodes) : 0.0},
        {"mean_variables_last_episode", n > 0 ? last_variables / n : 0.0},
    };
  }

  nlohmann::json comparisons = nlohmann::json::array();
  for (const Comparison& c : spec.comparisons) {
    P2P_CHECK_MSG(groups.contains(c.better) && groups.contains(c.worse),
                  fmt::format("{} > {}: not agents of the summary", c.better, c.worse).c_str());
    P2P_CHECK(c.first_episode >= 1 && c.first_episode <= c.last_episode &&
              c.last_episode <= spec.episodes);
    const auto& better_trials = groups.at(c.better);
    const auto& worse_trials = groups.at(c.worse);
    const std::vector<double> better_means =
        WindowMeans(better_trials, c.first_episode, c.last_episode);
    const std::vector<double> worse_means =
        WindowMeans(worse_trials, c.first_episode, c.last_episode);
    const SampleStats b = Describe(better_means);
    const SampleStats w = Describe(worse_means);
    const std::optional<WelchResult> test = WelchTTest(b, w);
    // The agents of trial k share its seeds, so trials pair up when both ran the same ones.
    const bool same_trials = std::equal(
        better_trials.begin(), better_trials.end(), worse_trials.begin(), worse_trials.end(),
        [](const auto& x, const auto& y) { return x.first == y.first; });
    const std::optional<WelchResult> paired =
        same_trials ? PairedTTest(better_means, worse_means) : std::nullopt;
    nlohmann::json item = {
        {"claim", fmt::format("{} > {} (episodes {}-{})", c.better, c.worse, c.first_episode,
                              c.last_episode)},
        {"better", c.better},
        {"worse", c.worse},
        {"episodes", {c.first_episode, c.last_episode}},
        {"metric", "per-trial mean hits over the episodes, Welch's t-test"},
        {"mean_better", b.mean},
        {"mean_worse", w.mean},
        {"n_better", b.n},
        {"n_worse", w.n},
        {"t", test ? Finite(test->t) : nullptr},
        {"df", test ? nlohmann::json(test->df) : nullptr},
        {"p_two_sided", test ? nlohmann::json(test->p_two_sided) : nullptr},
        {"p_one_sided", test ? nlohmann::json(test->p_greater) : nullptr},
        {"significant", test.has_value() && test->p_greater < kSignificance},
        {"paired", paired ? nlohmann::json{{"t", Finite(paired->t)},
                                           {"df", paired->df},
                                           {"p_one_sided", paired->p_greater},
                                           {"significant", paired->p_greater < kSignificance}}
                          : nlohmann::json(nullptr)},
    };
    comparisons.push_back(std::move(item));
  }

  nlohmann::json summary = {
      {"experiment", spec.experiment},
      {"trials", spec.trials},
      {"trials_included", all_trials.size()},
      {"episodes", spec.episodes},
      {"seed", spec.seed},
      {"seed_derivation", spec.seed_derivation},
      {"world_config", spec.world_config},
      {"world_overrides", spec.world_overrides},
      {"agent_order", order},
      {"agents", agents},
      {"comparisons", comparisons},
  };
  if (!spec.shard.empty()) summary["shard"] = spec.shard;
  return summary;
}

}  // namespace bootstrap::analysis
