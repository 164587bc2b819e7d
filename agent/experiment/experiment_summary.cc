#include "agent/experiment/experiment_summary.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <string>
#include <utility>

namespace bootstrap::experiment {
namespace {

bool HasArm(const ExperimentConfig& config, const std::string& name) {
  return std::any_of(config.arms.begin(), config.arms.end(),
                     [&](const Arm& a) { return a.name == name; });
}

std::string ArmOf(const Setting& setting, const std::string& role) {
  for (const auto& [r, arm] : setting.arms) {
    if (r == role) return arm;
  }
  return "";
}

// A setting row's entry for one arm, from its summary.json agent.
nlohmann::json ArmRow(const nlohmann::json& agent) {
  const int trials = agent["trials"].get<int>();
  const int cap = agent["trials_reaching_cap"].get<int>();
  const auto [low, high] = WilsonInterval95(cap, trials);
  return {{"mean_hits_all_episodes", agent["mean_hits_all_episodes"]},
          {"ci95_all_episodes", agent["ci95_all_episodes"]},
          {"trials", trials},
          {"trials_reaching_cap", cap},
          {"cap_share", trials > 0 ? static_cast<double>(cap) / trials : 0.0},
          {"cap_share_ci95", {low, high}},
          {"mean_variables_last_episode", agent["mean_variables_last_episode"]}};
}

}  // namespace

std::pair<double, double> WilsonInterval95(int successes, int n) {
  if (n <= 0) return {0.0, 1.0};
  constexpr double z = 1.959963984540054;  // the standard normal's 0.975 quantile
  const double nn = n;
  const double p = successes / nn;
  const double denominator = 1 + z * z / nn;
  const double centre = (p + z * z / (2 * nn)) / denominator;
  const double half = z * std::sqrt(p * (1 - p) / nn + z * z / (4 * nn * nn)) / denominator;
  return {std::max(0.0, centre - half), std::min(1.0, centre + half)};
}

std::vector<Setting> Settings(const ExperimentConfig& config) {
  std::vector<Setting> settings;
  const auto add_role = [&](Setting& s, const std::string& role, const std::string& arm) {
    if (HasArm(config, arm)) s.arms.emplace_back(role, arm);
  };
  if (config.kind == ExperimentKind::kRefinementReadings) {
    for (const RefinementReading& reading : RefinementReadings()) {
      Setting s{reading.name, reading.description, {}};
      add_role(s, "full", "full");
      add_role(s, "loi", "loi/" + (reading.applies_to_loi ? reading.name : std::string("default")));
      add_role(s, "loo", "loo/" + reading.name);
      if (!s.arms.empty()) settings.push_back(std::move(s));
    }
  } else if (config.kind == ExperimentKind::kIteration) {
    for (const WorldChange& change : WorldChanges()) {
      Setting s{change.name, change.description, {}};
      for (const auto& [role, kind] : IterationRoles()) {
        add_role(s, role, role + "/" + change.name);
      }
      if (!s.arms.empty()) settings.push_back(std::move(s));
    }
  } else if (config.kind == ExperimentKind::kRobustness) {
    for (const WorldVariant& variant : WorldVariants()) {
      Setting s{variant.name, variant.description, {}};
      add_role(s, "full", "full/" + variant.name);
      add_role(s, "loi", "loi/" + variant.name);
      if (!s.arms.empty()) settings.push_back(std::move(s));
    }
  } else if (config.kind == ExperimentKind::kLandmarks) {
    for (const WorldVariant& world : LandmarkWorlds()) {
      Setting s{world.name, world.description, {}};
      add_role(s, "fixed", "fixed/" + world.name);
      add_role(s, "learned", "learned/" + world.name);
      if (!s.arms.empty()) settings.push_back(std::move(s));
    }
  }
  return settings;
}

std::vector<analysis::Comparison> PaperComparisons(const ExperimentConfig& config) {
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
          if (arm.name != "y_r - y_p" && arm.name != "y_l - y_p")
            pairs.emplace_back(best, arm.name);
        }
      }
      break;
    case ExperimentKind::kFig6Tiles:
      pairs = {{"qual-derived", "tile-derived"},
               {"tile-derived", "tile-surface"},
               {"qual-derived", "tile-surface"}};
      break;
    case ExperimentKind::kRefinementReadings:
    case ExperimentKind::kRobustness:
      for (const Setting& s : Settings(config)) {
        const std::string loi = ArmOf(s, "loi");
        const std::string loo = ArmOf(s, "loo");
        const std::string full = ArmOf(s, "full");
        for (const auto& pair : {std::pair{loi, loo}, std::pair{loi, full}, std::pair{loo, full}}) {
          if (std::find(pairs.begin(), pairs.end(), pair) == pairs.end()) pairs.push_back(pair);
        }
      }
      first = std::max(1, config.episodes - 9);
      break;
    case ExperimentKind::kLandmarks:
      // Both directions: learned must beat fixed on the centre band and not lose on the
      // default world.
      for (const Setting& s : Settings(config)) {
        pairs.emplace_back(ArmOf(s, "learned"), ArmOf(s, "fixed"));
        pairs.emplace_back(ArmOf(s, "fixed"), ArmOf(s, "learned"));
      }
      first = std::max(1, config.episodes - 9);
      break;
    case ExperimentKind::kIteration: {
      // Iterating against each other arm after the change, then before it.
      std::vector<analysis::Comparison> out;
      const int change = std::min(kIterationChangeEpisode, config.episodes);
      for (const auto& [from, to] :
           {std::pair{change, config.episodes}, std::pair{1, change - 1}}) {
        if (from > to) continue;
        for (const Setting& s : Settings(config)) {
          const std::string iterating = ArmOf(s, "iterating");
          for (const std::string& other :
               {ArmOf(s, "one-shot"), ArmOf(s, "scratch"), ArmOf(s, "truth")}) {
            if (!iterating.empty() && !other.empty()) out.push_back({iterating, other, from, to});
          }
        }
      }
      return out;
    }
  }
  std::vector<analysis::Comparison> out;
  for (const auto& [better, worse] : pairs) {
    if (HasArm(config, better) && HasArm(config, worse)) {
      out.push_back({better, worse, first, config.episodes});
    }
  }
  // fig5 (and the experiments over its agents) also over all episodes: the learning agents meet the
  // step cap late in a trial, so the last episodes alone hide differences in how fast they learn.
  if (first > 1) {
    const size_t n = out.size();
    for (size_t i = 0; i < n; ++i) out.push_back({out[i].better, out[i].worse, 1, config.episodes});
  }
  return out;
}

analysis::SummarySpec MakeSummarySpec(const ExperimentConfig& config) {
  const nlohmann::json manifest = ManifestJson(config);
  analysis::SummarySpec spec;
  spec.experiment = manifest["experiment"].get<std::string>();
  spec.trials = config.trials;
  spec.episodes = config.episodes;
  spec.seed = config.seed;
  spec.seed_derivation = manifest["seed_derivation"].get<std::string>();
  spec.world_config = config.world_config;
  spec.world_overrides = manifest["world_overrides"];
  for (const auto& agent : manifest["agents"]) {
    spec.agents.push_back({agent["name"].get<std::string>(), agent["kind"].get<std::string>(),
                           agent["variable"].get<std::string>()});
  }
  spec.comparisons = PaperComparisons(config);
  if (config.shard.count > 1) spec.shard = config.shard.ToString();
  return spec;
}

nlohmann::json SettingRows(const ExperimentConfig& config, const nlohmann::json& summary,
                           const nlohmann::json& survey) {
  const nlohmann::json manifest = ManifestJson(config);
  nlohmann::json manifest_arms = nlohmann::json::object();
  for (const auto& arm : manifest["agents"]) {
    manifest_arms[arm["name"].get<std::string>()] = arm;
  }
  nlohmann::json rows = nlohmann::json::array();
  for (const Setting& s : Settings(config)) {
    nlohmann::json row = {{"setting", s.name}, {"description", s.description}};
    std::set<std::string> arms;
    for (const auto& [role, arm] : s.arms) {
      nlohmann::json entry = ArmRow(summary["agents"][arm]);
      entry["agent"] = arm;
      entry["manifest"] = manifest_arms[arm];
      row[role] = std::move(entry);
      arms.insert(arm);
    }
    nlohmann::json comparisons = nlohmann::json::array();
    for (const auto& c : summary["comparisons"]) {
      if (!arms.contains(c["better"].get<std::string>()) ||
          !arms.contains(c["worse"].get<std::string>())) {
        continue;
      }
      const auto& paired = c["paired"];
      comparisons.push_back(
          {{"claim", c["claim"]},
           {"episodes", c["episodes"]},
           {"mean_better", c["mean_better"]},
           {"mean_worse", c["mean_worse"]},
           {"p_one_sided", c["p_one_sided"]},
           {"paired_p_one_sided", paired.is_null() ? nlohmann::json() : paired["p_one_sided"]}});
    }
    row["comparisons"] = std::move(comparisons);
    if (survey.is_object() && survey.contains(s.name)) row["perception"] = survey[s.name];
    rows.push_back(std::move(row));
  }
  return rows;
}

}  // namespace bootstrap::experiment
