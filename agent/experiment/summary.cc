#include "agent/experiment/summary.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>

#include <fmt/format.h>

#include "agent/experiment/statistics.h"
#include "common/check.h"

namespace bootstrap::experiment {
namespace {

constexpr double kSignificance = 0.05;

// Per trial of one agent: its rows by episode (index episode - 1).
using TrialsOfAgent = std::map<int, std::vector<const TrialRow*>>;

std::map<std::string, TrialsOfAgent> GroupRows(const ExperimentConfig& config,
                                               const std::vector<TrialRow>& rows) {
  std::map<std::string, TrialsOfAgent> groups;
  for (const Arm& arm : config.arms) groups[arm.name];
  for (const TrialRow& row : rows) {
    auto it = groups.find(row.agent);
    P2P_CHECK_MSG(it != groups.end(), row.agent.c_str());
    P2P_CHECK(row.episode >= 1 && row.episode <= config.episodes);
    auto& episodes = it->second[row.trial];
    episodes.resize(static_cast<size_t>(config.episodes), nullptr);
    episodes[static_cast<size_t>(row.episode - 1)] = &row;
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
    for (int e = first; e <= last; ++e) sum += episodes[static_cast<size_t>(e - 1)]->hits;
    means.push_back(sum / (last - first + 1));
  }
  return means;
}

bool HasArm(const ExperimentConfig& config, const std::string& name) {
  return std::any_of(config.arms.begin(), config.arms.end(),
                     [&](const Arm& a) { return a.name == name; });
}

// JSON has no infinities: a degenerate test's infinite t is written as null.
nlohmann::json Finite(double v) { return std::isfinite(v) ? nlohmann::json(v) : nullptr; }

}  // namespace

std::vector<Comparison> PaperComparisons(const ExperimentConfig& config) {
  std::vector<std::pair<std::string, std::string>> pairs;
  int first = 1;
  switch (config.kind) {
    case ExperimentKind::kFig5:
      pairs = {{"full", "random"}, {"loi", "random"}, {"loo", "random"},
               {"loi", "full"},    {"loo", "full"},   {"loi", "loo"}};
      first = std::max(1, config.episodes - 9);
      break;
    case ExperimentKind::kFig6Loi:
      for (const std::string best : {"y_r - y_p", "y_l - y_p"}) {
        for (const Arm& arm : config.arms) {
          if (arm.name != "y_r - y_p" && arm.name != "y_l - y_p") pairs.push_back({best, arm.name});
        }
      }
      break;
    case ExperimentKind::kFig6Tiles:
      pairs = {{"qual-derived", "tile-derived"},
               {"tile-derived", "tile-surface"},
               {"qual-derived", "tile-surface"}};
      break;
  }
  std::vector<Comparison> out;
  for (const auto& [better, worse] : pairs) {
    if (HasArm(config, better) && HasArm(config, worse)) {
      out.push_back({better, worse, first, config.episodes});
    }
  }
  // fig5 also over all episodes: the learning agents meet the step cap late in a trial, so
  // the last episodes alone hide differences in how fast they learn.
  if (first > 1) {
    const size_t n = out.size();
    for (size_t i = 0; i < n; ++i) out.push_back({out[i].better, out[i].worse, 1, config.episodes});
  }
  return out;
}

nlohmann::json BuildSummary(const ExperimentConfig& config, const std::vector<TrialRow>& rows) {
  const auto groups = GroupRows(config, rows);
  const auto manifest = ManifestJson(config);

  nlohmann::json agents = nlohmann::json::object();
  nlohmann::json order = nlohmann::json::array();
  std::map<int, bool> all_trials;
  for (size_t a = 0; a < config.arms.size(); ++a) {
    const Arm& arm = config.arms[a];
    const TrialsOfAgent& trials = groups.at(arm.name);
    order.push_back(arm.name);
    nlohmann::json mean = nlohmann::json::array();
    nlohmann::json low = nlohmann::json::array();
    nlohmann::json high = nlohmann::json::array();
    std::vector<double> values;
    for (int e = 1; e <= config.episodes; ++e) {
      values.clear();
      for (const auto& [trial, episodes] : trials) {
        values.push_back(episodes[static_cast<size_t>(e - 1)]->hits);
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
                                  [](const TrialRow* r) { return r->reached_cap; });
      for (const TrialRow* r : episodes) steps += r->steps;
      last_variables += static_cast<double>(episodes.back()->variables.size());
    }
    const int n = static_cast<int>(trials.size());
    const SampleStats overall = Describe(WindowMeans(trials, 1, config.episodes));
    const Interval overall_ci = MeanConfidenceInterval(overall);
    agents[arm.name] = {
        {"kind", manifest["agents"][a]["kind"]},
        {"variable", arm.variable},
        {"trials", n},
        {"mean_hits", mean},
        {"ci95_low", low},
        {"ci95_high", high},
        {"mean_hits_all_episodes", overall.mean},
        {"ci95_all_episodes", {overall_ci.low, overall_ci.high}},
        {"trials_reaching_cap", reaching_cap},
        {"mean_steps", n > 0 ? steps / (static_cast<double>(n) * config.episodes) : 0.0},
        {"mean_variables_last_episode", n > 0 ? last_variables / n : 0.0},
    };
  }

  nlohmann::json comparisons = nlohmann::json::array();
  for (const Comparison& c : PaperComparisons(config)) {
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
      {"experiment", manifest["experiment"]},
      {"trials", config.trials},
      {"trials_included", all_trials.size()},
      {"episodes", config.episodes},
      {"seed", config.seed},
      {"seed_derivation", manifest["seed_derivation"]},
      {"world_config", config.world_config},
      {"world_overrides", manifest["world_overrides"]},
      {"agent_order", order},
      {"agents", agents},
      {"comparisons", comparisons},
  };
  if (config.shard.count > 1) summary["shard"] = config.shard.ToString();
  return summary;
}

}  // namespace bootstrap::experiment
