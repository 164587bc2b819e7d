#pragma once

// ExperimentWatcher: one `bootstrap-agent experiment --out DIR` followed as the directory grows
// (docs/experiments.md, "Files written"; docs/WEB.md, "Experiments"). It reads the manifest
// (experiment.json) once it appears and every unit file (units/trial-NNNNNN-agent-AA.csv,
// written atomically, so a present unit is complete and never changes) once, and keeps every
// row. From them: each arm's learning curve (per episode, the mean hits over the trials done
// and its 95% confidence interval, as summary.json computes them), the units done and an
// estimated time to finish. A finished run's directory reads the same way.
//
// Not thread-safe: the gateway calls it from its I/O thread alone.

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace pong::web {

// One arm's curve at one episode: over the `trials` trials whose unit of that arm is done.
struct CurvePoint {
  int episode = 0;  // 1-based
  int trials = 0;
  double mean_hits = 0;
  double ci95_low = 0;  // mean ± t(0.975, n-1) s/sqrt(n); the mean itself when n < 2
  double ci95_high = 0;
};

class ExperimentWatcher {
 public:
  explicit ExperimentWatcher(std::filesystem::path dir);

  // Reads what is new in the directory: the manifest while it is missing, then every unit file
  // not read yet. A directory that does not exist yet is waited for (an experiment about to
  // start); an unreadable manifest or unit is reported by error() and read again next time.
  void Refresh();

  const std::filesystem::path& dir() const { return dir_; }
  // Why the last Refresh could not read something, naming the file; empty when all was read.
  const std::string& error() const { return error_; }
  bool has_manifest() const { return !arms_.empty(); }
  const std::string& experiment() const { return experiment_; }
  const std::vector<std::string>& arms() const { return arms_; }
  int units_done() const { return static_cast<int>(units_.size()); }
  int units_total() const { return units_total_; }
  int trials_planned() const { return trials_in_shard_; }
  int episodes() const { return episodes_; }
  int rows() const { return rows_; }
  // Trials every arm of which is done.
  int trials_done() const;
  // Seconds until every unit is done, at the rate units have been finishing (their files'
  // modification times); nullopt while fewer than two units are done; 0 when finished.
  std::optional<double> eta_seconds() const;

  // Arm `arm`'s curve, one point per episode any of its units holds, by episode.
  std::vector<CurvePoint> Curve(int arm) const;

  // Every row read, as trials.csv holds them: its header, then each unit's rows by trial, then
  // arm. For a finished run this is trials.csv byte for byte.
  std::string RowsCsv() const;
  // The curves: "agent,episode,trials,mean_hits,ci95_low,ci95_high", arms in order, each value
  // in the shortest form that reads back exactly.
  std::string CurvesCsv() const;
  // The status and curves as JSON for the page: {"dir", "experiment", "error", "arms",
  // "episodes", "trials_planned", "trials_done", "units_done", "units_total", "rows",
  // "finished", "eta_seconds", "curves": [[{"episode", "trials", "mean", "low", "high"}]]}.
  std::string Json() const;

 private:
  struct Unit {
    std::string rows;                          // its lines after the header, each ending in '\n'
    std::vector<std::pair<int, double>> hits;  // (episode, hits) of each row
    double finished_at = 0;                    // the file's modification time, s since the epoch
  };

  void ReadManifest();
  void ReadUnits();

  std::filesystem::path dir_;
  std::string error_;
  std::string experiment_;
  std::vector<std::string> arms_;
  int episodes_ = 0;
  int trials_in_shard_ = 0;
  int units_total_ = 0;
  int rows_ = 0;
  std::string header_;
  std::map<std::pair<int, int>, Unit> units_;  // by (trial, arm)
};

}  // namespace pong::web
