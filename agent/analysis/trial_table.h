#pragma once

// TrialRow and trials.csv: one row per (agent, trial, episode). The CSV is the experiment's
// raw result; summary.json and the plots are computed from it alone, so a run, a resumed run
// and a merge of shards that hold the same rows give the same summary.
//
// Format: a header line, then one line per row, columns
//   agent,trial,episode,hits,steps,return,reached_cap,variables,world_seed,agent_seed
// trial is 0-based, episode 1-based; reached_cap is 0 or 1; return is printed shortest
// round-trip; agent and variables are double-quoted, variables joined by ';'.

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "agent/core/episode_record.h"
#include "pong/common/status.h"

namespace bootstrap::analysis {

// One episode of one trial of one agent: the episode's record and where it came from.
struct TrialRow {
  std::string agent;        // the agent's name in the experiment
  int trial = 0;            // 0-based trial index
  uint64_t world_seed = 0;  // the seeds trial `trial` ran with
  uint64_t agent_seed = 0;
  EpisodeRecord record;  // record.episode is 1-based

  friend bool operator==(const TrialRow&, const TrialRow&) = default;
};

// The header line, with its '\n'.
std::string CsvHeader();
// One row as a CSV line, with its '\n'.
std::string FormatCsvRow(const TrialRow& row);
// The header and all rows.
std::string FormatCsv(const std::vector<TrialRow>& rows);

// Parses a whole CSV text written by FormatCsv. kDataLoss naming the line on a wrong header,
// a missing final newline (a torn write), a wrong column count or an unparseable value.
p2p::Result<std::vector<TrialRow>> ParseCsv(std::string_view text);

}  // namespace bootstrap::analysis
