#include "agent/experiment/experiment_summary.h"

#include <algorithm>
#include <string>
#include <utility>

namespace bootstrap::experiment {
namespace {

bool HasArm(const ExperimentConfig& config, const std::string& name) {
  return std::any_of(config.arms.begin(), config.arms.end(),
                     [&](const Arm& a) { return a.name == name; });
}

}  // namespace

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
  std::vector<analysis::Comparison> out;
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

}  // namespace bootstrap::experiment
