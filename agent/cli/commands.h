#pragma once

// The subcommands of bootstrap-agent. Each Add*Command registers one CLI11 subcommand and its
// callback; main.cc only calls these. Every command accepts --server ENDPOINT (repeatable;
// none = embedded server).

#include <CLI/CLI.hpp>

namespace bootstrap::cli {

void AddRandomCommand(CLI::App& app);      // random: = train --agent random (train_command.cc)
void AddPerceiveCommand(CLI::App& app);    // perceive: Table I from pixels (perceive_command.cc)
void AddTrainCommand(CLI::App& app);       // train: one trial of any agent (train_command.cc)
void AddExperimentCommand(CLI::App& app);  // experiment fig5|fig6-loi|fig6-tiles
void AddMergeCommand(CLI::App& app);       // merge: combine experiment shards

}  // namespace bootstrap::cli
