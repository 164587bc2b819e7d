#pragma once

// The subcommands of bootstrap-agent. Each Add*Command registers one CLI11 subcommand and its
// callback; main.cc only calls these. Every command accepts --server ENDPOINT (repeatable;
// none = embedded server).

#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <string>

#include "pong/common/status.h"

namespace bootstrap::cli {

void AddRandomCommand(CLI::App& app);      // random: = train --agent random (train_command.cc)
void AddPerceiveCommand(CLI::App& app);    // perceive: Table I from pixels (perceive_command.cc)
void AddTrainCommand(CLI::App& app);       // train: one trial of any agent (train_command.cc)
void AddExperimentCommand(CLI::App& app);  // experiment fig5|fig6-loi|fig6-tiles
void AddMergeCommand(CLI::App& app);       // merge: combine experiment shards

// Prints "error: MESSAGE" to stderr and returns the exit status of a command that failed.
inline int Fail(const std::string& message) {
  fmt::print(stderr, "error: {}\n", message);
  return 1;
}
inline int Fail(const p2p::Status& status) { return Fail(status.message()); }

}  // namespace bootstrap::cli
