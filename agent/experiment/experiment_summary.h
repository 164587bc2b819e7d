#pragma once

// What summary.json (agent/analysis/summary.h) says of an experiment: the paper's claims for
// its figure, and the description of the run the analysis records with the statistics.

#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "agent/analysis/summary.h"
#include "agent/experiment/experiment_config.h"

namespace bootstrap::experiment {

// The paper's claims for this experiment, restricted to agents the config has.
//   fig5: full > random, loi > random, loo > random, loi > full, loo > full, loi > loo,
//        each over the last 10 episodes (21-30) and then, when there are more than 10, each
//        over all episodes.
//   fig6-loi (all episodes): "y_r - y_p" and "y_l - y_p" each > every other variable.
//   fig6-tiles (all episodes): qual-derived > tile-derived > tile-surface, and
//        qual-derived > tile-surface.
//   refinement-readings, per reading, as fig5: its loi > its loo, its loi > full, its loo >
//        full (the loo-full reading's loi is the default's).
//   robustness, per variant, as fig5: loi > full.
//   landmarks, per world, as fig5: learned > fixed and fixed > learned.
std::vector<analysis::Comparison> PaperComparisons(const ExperimentConfig& config);

// One setting of an experiment that has them (a reading of refinement-readings, a variant of
// robustness, a world of landmarks) and its arms by role ("full", "loi", "loo"; "fixed",
// "learned"), in role order.
struct Setting {
  std::string name;
  std::string description;
  std::vector<std::pair<std::string, std::string>> arms;  // (role, arm name)
};

// The settings of `config` that have arms in it, in the order of RefinementReadings() or
// WorldVariants(), with those arms; empty for the paper's figures.
std::vector<Setting> Settings(const ExperimentConfig& config);

// summary.json's "settings": one row per setting of Settings(config), from `summary`
// (BuildSummary's): setting, description, per role the arm ("agent", and "manifest": its entry
// in the manifest, with its refinement and world overrides), its mean hits over all
// episodes with the 95% interval, trials reaching the cap with the Wilson 95% interval of that
// share, mean variables in use in the last episode; and the comparisons between its arms
// (claim, episodes, means, Welch and paired one-sided p); and "perception", the setting's entry
// of `survey` (SummarizeSurvey's, perception_survey.h) when `survey` has one.
nlohmann::json SettingRows(const ExperimentConfig& config, const nlohmann::json& summary,
                           const nlohmann::json& survey = nlohmann::json::object());

// The Wilson score interval (95%) of a share of `successes` in `n` trials; [0, 1] for n = 0.
std::pair<double, double> WilsonInterval95(int successes, int n);

// The summary's description of `config`: its manifest's experiment, counts, seeds, world and
// agents (ManifestJson), the shard when it is one of several, and PaperComparisons(config).
analysis::SummarySpec MakeSummarySpec(const ExperimentConfig& config);

}  // namespace bootstrap::experiment
