#pragma once

// ExperimentConfig: what one experiment run is (docs/experiments.md): which figure, how many
// trials of how many episodes, the root seed, the agents ("arms") compared, the world and the
// shard of the trials this process runs. Everything that decides the results is recorded in
// the run's manifest (ManifestJson), so a resumed or merged run can check it continues the
// same experiment.
//
// Seeds (documented derivation): trial k (0-based) of every arm runs with
//   world_seed = p2p::DeriveSeed(seed, "world", k),  agent_seed = p2p::DeriveSeed(seed, "agent", k)
// so trial k's result depends only on (seed, k, arm), never on --jobs, sharding or resumption,
// and all arms of trial k meet the same worlds (common random numbers for the comparisons).

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "agent/learning/variable.h"
#include "agent/runtime/trial.h"
#include "common/status.h"

namespace bootstrap::experiment {

// The paper's experiments. Command-line names in brackets.
enum class ExperimentKind {
  kFig5,       // [fig5] random vs full vs leave-one-in vs leave-one-out
  kFig6Loi,    // [fig6-loi] each qualitative derived variable alone
  kFig6Tiles,  // [fig6-tiles] qualitative vs tile coding over the derived and surface spaces
};

std::string ExperimentKindName(ExperimentKind kind);
// Parses "fig5", "fig6-loi" or "fig6-tiles"; kInvalidArgument otherwise.
p2p::Result<ExperimentKind> ParseExperimentKind(const std::string& name);

// One agent of an experiment. `name` keys the agent in trials.csv and summary.json.
struct Arm {
  std::string name;                                     // e.g. "full", "y_l - y_p"
  runtime::AgentKind kind = runtime::AgentKind::kFull;  // what RunTrial runs
  std::optional<learning::Variable> variable;           // kSingleVariable only

  friend bool operator==(const Arm&, const Arm&) = default;
};

// The share of trials one process runs: trial k belongs to shard k % count.
struct Shard {
  int index = 0;  // 0 <= index < count
  int count = 1;  // >= 1

  bool Owns(int trial) const { return trial % count == index; }
  std::string ToString() const;  // "index/count"
  friend bool operator==(const Shard&, const Shard&) = default;
};

// Parses "i/n" (0 <= i < n); kInvalidArgument with the expected form otherwise.
p2p::Result<Shard> ParseShard(const std::string& text);

struct ExperimentConfig {
  ExperimentKind kind = ExperimentKind::kFig5;
  int trials = 200;       // trials per arm, >= 1
  int episodes = 30;      // learning episodes per trial, >= 1
  uint64_t seed = 1;      // the root seed
  std::vector<Arm> arms;  // at least one, names unique
  // Overrides of the server's world defaults, passed to every trial (unset = defaults).
  pong::v1::WorldConfig world_overrides;
  // The effective world configuration (every field), recorded in the manifest and summary.
  // The caller fills it, e.g. from the WorldSpec of a world created with world_overrides.
  nlohmann::json world_config = nlohmann::json::object();
  Shard shard;

  // kInvalidArgument naming the first bad field.
  p2p::Status Validate() const;
};

// The paper's trial and episode counts: fig5 200 x 30, fig6-loi 50 x 40 (the paper gives 40
// episodes and no trial count; 50 is this project's choice, as in fig6 right), fig6-tiles
// 50 x 10.
int DefaultTrials(ExperimentKind kind);
int DefaultEpisodes(ExperimentKind kind);

// The arms of an experiment. fig5: random, full, loi, loo. fig6-tiles: qual-derived,
// tile-derived, tile-surface. fig6-loi: one kSingleVariable arm per entry of `variables`,
// named after it (the derived variables' names come from perception; the caller passes them).
std::vector<Arm> DefaultArms(ExperimentKind kind,
                             const std::vector<learning::Variable>& variables = {});

// A config with the defaults above for `kind`.
ExperimentConfig DefaultConfig(ExperimentKind kind,
                               const std::vector<learning::Variable>& variables = {});

// The seeds of trial k under `root` (see the file comment).
uint64_t TrialWorldSeed(uint64_t root, int trial);
uint64_t TrialAgentSeed(uint64_t root, int trial);

// The TrialSpec of trial k of `arm`.
runtime::TrialSpec MakeTrialSpec(const ExperimentConfig& config, const Arm& arm, int trial);

// Everything that decides the results, as JSON (experiment, trials, episodes, seed, arms,
// world overrides and effective world config), without the shard. Two runs whose manifests
// are equal produce the same trial results.
nlohmann::json ManifestJson(const ExperimentConfig& config);

// The inverse of ManifestJson (the shard is left at 0/1). kDataLoss naming the bad field when
// `manifest` was not written by ManifestJson.
p2p::Result<ExperimentConfig> ConfigFromManifest(const nlohmann::json& manifest);

}  // namespace bootstrap::experiment
