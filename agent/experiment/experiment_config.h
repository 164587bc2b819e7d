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
// An arm may carry its own reading of refinement and its own world overrides (the
// refinement-readings and robustness experiments); both are part of the manifest.

#include <algorithm>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "agent/learning/variable.h"
#include "agent/runtime/trial.h"
#include "pong/common/status.h"

namespace bootstrap::experiment {

// The paper's experiments. Command-line names in brackets.
enum class ExperimentKind {
  kFig5,       // [fig5] random vs full vs leave-one-in vs leave-one-out
  kFig6Loi,    // [fig6-loi] each qualitative derived variable alone
  kFig6Tiles,  // [fig6-tiles] qualitative vs tile coding over the derived and surface spaces
  // [refinement-readings] fig5's full, loi and loo under each reading of refinement
  kRefinementReadings,
  // [robustness] full and loi over world variants (noise, english, direction, field size)
  kRobustness,
  // [landmarks] fixed (0 alone) vs learned landmarks, on the default world and the centre band
  kLandmarks,
  // [iteration] representation iteration: iterating, one-shot and scratch agents over worlds
  // that change at an episode
  kIteration,
};

std::string ExperimentKindName(ExperimentKind kind);
// Parses an experiment's command-line name (above); kInvalidArgument otherwise.
p2p::Result<ExperimentKind> ParseExperimentKind(const std::string& name);

// One agent of an experiment. `name` keys the agent in trials.csv and summary.json.
struct Arm {
  std::string name;                                     // e.g. "full", "y_l - y_p"
  runtime::AgentKind kind = runtime::AgentKind::kFull;  // what RunTrial runs
  std::optional<learning::Variable> variable;           // kSingleVariable only
  // The reading of refinement (RefinementReadings()) or world variant (WorldVariants()) the
  // arm runs under; empty for the paper's figures.
  std::string setting;
  // The refinement the arm's trials use (loi/loo; the others ignore it).
  learning::RefinementConfig refinement;
  // World overrides of this arm, applied over ExperimentConfig::world_overrides.
  runtime::WorldOverrides world_overrides;
  // The change its world makes at a learning episode (runtime::TrialSpec::change), or none.
  std::optional<pong::v1::ScheduledChange> change;

  friend bool operator==(const Arm& a, const Arm& b) {
    const auto same_change = [](const auto& x, const auto& y) {
      return x.has_value() == y.has_value() &&
             (!x || x->SerializeAsString() == y->SerializeAsString());
    };
    return a.name == b.name && a.kind == b.kind && a.variable == b.variable &&
           a.setting == b.setting && a.refinement == b.refinement &&
           a.world_overrides == b.world_overrides && same_change(a.change, b.change);
  }
};

// A reading of refinement (refinement.h): what the paper leaves open, decided one way.
struct RefinementReading {
  std::string name;  // e.g. "default", "eval-1"; the setting of its arms
  std::string description;
  learning::RefinementConfig refinement;
  // The reading changes leave-one-in (every reading but "loo-full", which only concerns
  // leave-one-out: its leave-one-in arm would repeat the default's).
  bool applies_to_loi = true;
};

// The readings refinement-readings compares, the default first: default (today's),
// loo-full (leave-one-out against the full set), eval-1 (1 evaluation episode per variable),
// eval-counted (evaluation episodes among the plotted episodes), reset (weights reset after
// refinement), redundant-0.95 (redundant variables dropped at a share of 0.95).
std::vector<RefinementReading> RefinementReadings();

// A variant of the world: overrides of the default world (docs/world.md).
struct WorldVariant {
  std::string name;  // e.g. "noise-0.001"; the setting of its arms
  std::string description;
  runtime::WorldOverrides overrides;
};

// The variants robustness runs, the default world ("clean": no noise, english 0) first:
// noise-0.001, noise-0.003, noise-0.01, english-0.5, random-x, small-150x100, large-450x300,
// large-600x400, paddles-15, paddles-60.
std::vector<WorldVariant> WorldVariants();

// The worlds `experiment landmarks` runs: "default" (the default world) and "centre-band-0.5"
// (a hit scores only off the paddles' centre band, docs/world.md), in this order.
std::vector<WorldVariant> LandmarkWorlds();

// A change of the world that iteration runs (docs/world.md, "Scheduled changes").
struct WorldChange {
  std::string name;  // e.g. "second-puck"; the setting of its arms
  std::string description;
  pong::v1::ScheduledChange change;  // its episode counts learning episodes
};

// The learning episode at which iteration's worlds change, of its 40 (DefaultEpisodes).
inline constexpr int kIterationChangeEpisode = 15;

// The changes iteration runs, each at kIterationChangeEpisode: second-puck, obstacle (a 10 x 40
// block at x 200, y 80, across the puck's path to the right paddle), paddles-50 (both paddles 50
// rows tall, from 30).
std::vector<WorldChange> WorldChanges();

// The roles of iteration's arms, in order, each named "<role>/<change>": iterating
// (runtime::AgentKind::kIterating), one-shot (loi: keeps its first representation), scratch
// (kScratch), truth (kTruth: over the true surface variables, ground_truth_perceiver.h).
std::vector<std::pair<std::string, runtime::AgentKind>> IterationRoles();

// The refining agent of robustness: leave-one-in, the paper's best (Fig. 5).
inline constexpr runtime::AgentKind kRobustnessRefiner = runtime::AgentKind::kLeaveOneIn;

// The share of trials one process runs: trial k belongs to shard k % count.
struct Shard {
  int index = 0;  // 0 <= index < count
  int count = 1;  // >= 1

  bool Owns(int trial) const { return trial % count == index; }
  // How many of trials 0 .. trials - 1 this shard owns.
  int OwnedTrials(int trials) const { return std::max(0, (trials - index + count - 1) / count); }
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
  runtime::WorldOverrides world_overrides;
  // How every trial's frames travel (runtime::TrialSpec::frames). Not recorded in the
  // manifest or summary: the results do not depend on it.
  pong::v1::FrameEncoding frames = pong::v1::FRAME_ENCODING_PACKED_BITS;
  // The effective world configuration (every field), recorded in the manifest and summary.
  // The caller fills it, e.g. from the WorldSpec of a world created with world_overrides.
  nlohmann::json world_config = nlohmann::json::object();
  Shard shard;

  // kInvalidArgument naming the first bad field.
  p2p::Status Validate() const;
};

// The paper's trial and episode counts: fig5 200 x 30, fig6-loi 50 x 40 (the paper gives 40
// episodes and no trial count; 50 is this project's choice, as in fig6 right), fig6-tiles
// 50 x 10; refinement-readings as fig5 (200 x 30), robustness and landmarks 50 x 30, iteration
// 50 x 40.
int DefaultTrials(ExperimentKind kind);
int DefaultEpisodes(ExperimentKind kind);

// The arms of an experiment. fig5: random, full, loi, loo. fig6-tiles: qual-derived,
// tile-derived, tile-surface. fig6-loi: one kSingleVariable arm per entry of `variables`,
// named after it (the derived variables' names come from perception; the caller passes them).
// refinement-readings: "full" (no reading changes it), then per reading R "loi/R" (when it
// applies to leave-one-in) and "loo/R". robustness: per variant V "full/V" and "loi/V".
// landmarks: per world W of LandmarkWorlds() "fixed/W" (full) and "learned/W" (landmarks).
// iteration: per change C, "<role>/C" for each of IterationRoles().
std::vector<Arm> DefaultArms(ExperimentKind kind,
                             const std::vector<learning::Variable>& variables = {});

// A config with the defaults above for `kind`.
ExperimentConfig DefaultConfig(ExperimentKind kind,
                               const std::vector<learning::Variable>& variables = {});

// The seeds of trial k under `root` (see the file comment).
uint64_t TrialWorldSeed(uint64_t root, int trial);
uint64_t TrialAgentSeed(uint64_t root, int trial);

// The TrialSpec of trial k of `arm`: the config's world overrides with the arm's over them,
// the arm's refinement.
runtime::TrialSpec MakeTrialSpec(const ExperimentConfig& config, const Arm& arm, int trial);

// Everything that decides the results, as JSON (experiment, trials, episodes, seed, arms,
// world overrides and effective world config), without the shard. Two runs whose manifests
// are equal produce the same trial results. An arm records its name, kind and variable, and
// its setting, refinement and world overrides when they are not the defaults.
nlohmann::json ManifestJson(const ExperimentConfig& config);

// The inverse of ManifestJson (the shard is left at 0/1). kDataLoss naming the bad field when
// `manifest` was not written by ManifestJson.
p2p::Result<ExperimentConfig> ConfigFromManifest(const nlohmann::json& manifest);

}  // namespace bootstrap::experiment
