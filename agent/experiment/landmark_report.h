#pragma once

// What `experiment landmarks` reports of the landmarks its learning arms learned
// (docs/experiments.md, "Landmarks"): read back from trials.csv's rows, where a landmark agent
// names each variable in use with its landmarks ("y_l - y_p {-8 0 8}",
// learning::LandmarkName), so resumed and merged runs report the same.

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "agent/analysis/trial_table.h"
#include "agent/experiment/experiment_config.h"

namespace bootstrap::experiment {

// A variable in use as trials.csv names it: its name and its landmarks ({0} when the name
// carries none). nullopt for text that has a brace but not the form "name {v v ...}".
struct NamedLandmarks {
  std::string variable;
  std::vector<double> landmarks;
};
std::optional<NamedLandmarks> ParseLandmarkName(const std::string& text);

// For every arm of kind `landmarks` in `config`, by arm name: "trials", one entry per trial
// ({"trial", "landmarks": {variable: [landmarks of its last episode]}} for the variables with
// a learned one), and "variables": per variable with a learned landmark in some trial,
// "trials" (how many) and "learned" (each learned value with its trial count, ascending).
nlohmann::json LandmarkReport(const ExperimentConfig& config,
                              const std::vector<analysis::TrialRow>& rows);

}  // namespace bootstrap::experiment
