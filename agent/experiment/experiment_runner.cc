#include "agent/experiment/experiment_runner.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <map>
#include <optional>

#include <fmt/format.h>

#include "agent/analysis/atomic_file.h"
#include "agent/analysis/plots.h"
#include "agent/analysis/summary.h"
#include "agent/analysis/trial_table.h"
#include "agent/experiment/experiment_summary.h"
#include "agent/experiment/progress_bar.h"
#include "agent/experiment/work_queue.h"

namespace bootstrap::experiment {
namespace {

namespace fs = std::filesystem;
using analysis::BuildSummary;
using analysis::FormatCsv;
using analysis::ParseCsv;
using analysis::ReadFile;
using analysis::TrialRow;
using analysis::WriteFileAtomically;
using analysis::WritePlots;

constexpr char kManifestFile[] = "experiment.json";
constexpr char kUnitsDir[] = "units";
constexpr char kEventsDir[] = "events";

// One (trial, agent) pair: the scheduling and persistence unit.
struct Unit {
  int trial = 0;
  int arm = 0;  // index into config.arms
};

fs::path UnitPath(const fs::path& out_dir, const Unit& u) {
  return out_dir / kUnitsDir / fmt::format("trial-{:06}-agent-{:02}.csv", u.trial, u.arm);
}

// The events of one finished unit that had any (representation iteration), written before the
// unit itself: a complete unit's events are complete.
fs::path EventsPath(const fs::path& out_dir, const Unit& u) {
  return out_dir / kEventsDir / fmt::format("trial-{:06}-agent-{:02}.json", u.trial, u.arm);
}

nlohmann::json EventsJson(const ExperimentConfig& config, const Unit& u,
                          const std::vector<runtime::TrialEvent>& events) {
  nlohmann::json out = nlohmann::json::array();
  for (const runtime::TrialEvent& e : events) {
    out.push_back({{"trial", u.trial},
                   {"agent", config.arms[static_cast<size_t>(u.arm)].name},
                   {"episode", e.episode},
                   {"step", e.step},
                   {"kind", e.kind},
                   {"frames_since_change", e.frames_since_change},
                   {"what", e.what},
                   {"kept", e.kept},
                   {"added", e.added},
                   {"dropped", e.dropped}});
  }
  return out;
}

std::vector<Unit> ShardUnits(const ExperimentConfig& config) {
  std::vector<Unit> units;
  for (int k = 0; k < config.trials; ++k) {
    if (!config.shard.Owns(k)) continue;
    for (int a = 0; a < static_cast<int>(config.arms.size()); ++a) units.push_back({k, a});
  }
  return units;
}

nlohmann::json ManifestWithShard(const ExperimentConfig& config) {
  nlohmann::json manifest = ManifestJson(config);
  manifest["shard"] = config.shard.ToString();
  return manifest;
}

std::string Abbreviate(const nlohmann::json& value) {
  std::string s = value.dump();
  return s.size() > 80 ? s.substr(0, 77) + "..." : s;
}

// Writes the manifest, or checks that the one in `out_dir` is the same.
p2p::Status ClaimDirectory(const fs::path& out_dir, const nlohmann::json& manifest) {
  std::error_code ec;
  fs::create_directories(out_dir / kUnitsDir, ec);
  if (ec) {
    return p2p::Unavailable(fmt::format("cannot create {}: {}", out_dir.string(), ec.message()));
  }
  const fs::path path = out_dir / kManifestFile;
  auto existing = ReadFile(path);
  if (!existing.ok()) {
    if (existing.status().code() != p2p::StatusCode::kNotFound) return existing.status();
    return WriteFileAtomically(path, manifest.dump(2) + "\n");
  }
  const auto old = nlohmann::json::parse(*existing, nullptr, /*allow_exceptions=*/false);
  if (old.is_discarded()) {
    return {p2p::StatusCode::kDataLoss,
            fmt::format("{} is not JSON; delete it or use another --out", path.string())};
  }
  if (old == manifest) return p2p::Status::Ok();
  std::string diff;
  for (const auto& [key, value] : manifest.items()) {
    const auto it = old.find(key);
    if (it == old.end() || *it != value) {
      diff += fmt::format("\n  {}: {} now, {} in the directory", key, Abbreviate(value),
                          it == old.end() ? "missing" : Abbreviate(*it));
    }
  }
  return p2p::FailedPrecondition(fmt::format(
      "{} holds a run of a different experiment; restart with the same arguments to resume "
      "it, or use another --out. Differences:{}",
      out_dir.string(), diff));
}

// Removes temporary files a killed run left behind (never the complete units).
void RemoveTempFiles(const fs::path& out_dir) {
  for (const char* dir : {kUnitsDir, kEventsDir}) {
    std::error_code ec;
    for (const auto& entry : fs::directory_iterator(out_dir / dir, ec)) {
      if (entry.path().extension() == ".tmp") fs::remove(entry.path(), ec);
    }
  }
}

p2p::Status ValidateUnitRows(const ExperimentConfig& config, const Unit& u,
                             const std::vector<TrialRow>& rows, const std::string& source) {
  const Arm& arm = config.arms[static_cast<size_t>(u.arm)];
  const auto bad = [&](const std::string& what) {
    return p2p::Status(p2p::StatusCode::kDataLoss,
                       fmt::format("{}: not a complete result of trial {} of agent '{}': {}; "
                                   "delete it to run that trial again",
                                   source, u.trial, arm.name, what));
  };
  if (rows.size() != static_cast<size_t>(config.episodes)) {
    return bad(fmt::format("{} episodes, expected {}", rows.size(), config.episodes));
  }
  const uint64_t world_seed = TrialWorldSeed(config.seed, u.trial);
  const uint64_t agent_seed = TrialAgentSeed(config.seed, u.trial);
  for (size_t i = 0; i < rows.size(); ++i) {
    const TrialRow& r = rows[i];
    if (r.agent != arm.name || r.trial != u.trial || r.record.episode != static_cast<int>(i) + 1) {
      return bad(fmt::format("row {} is agent '{}' trial {} episode {}", i + 1, r.agent, r.trial,
                             r.record.episode));
    }
    if (r.world_seed != world_seed || r.agent_seed != agent_seed) {
      return bad(
          fmt::format("row {} has other seeds than the root seed {} gives", i + 1, config.seed));
    }
  }
  return p2p::Status::Ok();
}

p2p::Result<std::vector<TrialRow>> LoadUnit(const ExperimentConfig& config, const fs::path& path,
                                            const Unit& u) {
  auto text = ReadFile(path);
  if (!text.ok()) return text.status();
  auto rows = ParseCsv(*text);
  if (!rows.ok()) {
    return p2p::Status(p2p::StatusCode::kDataLoss,
                       fmt::format("{}: {}", path.string(), rows.status().message()));
  }
  if (auto s = ValidateUnitRows(config, u, *rows, path.string()); !s.ok()) return s;
  return std::move(rows).value();
}

// Whether `records` are episodes 1..episodes, in order.
bool AreEpisodesOneTo(const std::vector<EpisodeRecord>& records, int episodes) {
  if (records.size() != static_cast<size_t>(episodes)) return false;
  for (size_t i = 0; i < records.size(); ++i) {
    if (records[i].episode != static_cast<int>(i) + 1) return false;
  }
  return true;
}

std::vector<TrialRow> ToRows(const ExperimentConfig& config, const Unit& u,
                             std::vector<EpisodeRecord> records) {
  std::vector<TrialRow> rows;
  rows.reserve(records.size());
  for (EpisodeRecord& r : records) {
    rows.push_back({config.arms[static_cast<size_t>(u.arm)].name, u.trial,
                    TrialWorldSeed(config.seed, u.trial), TrialAgentSeed(config.seed, u.trial),
                    std::move(r)});
  }
  return rows;
}

// Rebuilds trials.csv, summary.json and the plots from the unit files of the config's shard.
p2p::Status Finalize(const ExperimentConfig& config, const fs::path& out_dir,
                     const RunOptions& options, RunReport& report) {
  std::vector<TrialRow> rows;
  for (const Unit& u : ShardUnits(config)) {
    auto unit_rows = LoadUnit(config, UnitPath(out_dir, u), u);
    if (!unit_rows.ok()) return unit_rows.status();
    rows.insert(rows.end(), unit_rows->begin(), unit_rows->end());
  }
  if (auto s = WriteFileAtomically(out_dir / "trials.csv", FormatCsv(rows)); !s.ok()) {
    return s;
  }
  // Every unit's events, by trial then agent, one JSON line each (only runs that have any).
  std::string events;
  for (const Unit& u : ShardUnits(config)) {
    std::error_code ec;
    if (!fs::exists(EventsPath(out_dir, u), ec)) continue;
    auto text = ReadFile(EventsPath(out_dir, u));
    if (!text.ok()) return text.status();
    const auto parsed = nlohmann::json::parse(*text, nullptr, /*allow_exceptions=*/false);
    if (!parsed.is_array()) {
      return p2p::Status(p2p::StatusCode::kDataLoss,
                         fmt::format("{} is not a list of events: delete it and its unit file to "
                                     "rerun that trial",
                                     EventsPath(out_dir, u).string()));
    }
    for (const auto& e : parsed) events += e.dump() + "\n";
  }
  if (!events.empty()) {
    if (auto s = WriteFileAtomically(out_dir / "events.jsonl", events); !s.ok()) return s;
  }
  report.summary = BuildSummary(MakeSummarySpec(config), rows);
  if (auto s = WriteFileAtomically(out_dir / "summary.json", report.summary.dump(2) + "\n");
      !s.ok()) {
    return s;
  }
  if (options.plots) {
    auto pngs = WritePlots(report.summary, out_dir);
    if (pngs.ok()) {
      report.plots = std::move(pngs).value();
    } else {
      std::fprintf(stderr, "warning: no plots: %s\n", pngs.status().message().c_str());
    }
  }
  return p2p::Status::Ok();
}

}  // namespace

p2p::Result<RunReport> RunExperiment(const ExperimentConfig& config, const fs::path& out_dir,
                                     const WorkerFactory& make_worker, const RunOptions& options) {
  if (auto s = config.Validate(); !s.ok()) return s;
  if (options.jobs < 1) {
    return p2p::InvalidArgument(fmt::format("jobs must be >= 1, got {}", options.jobs));
  }
  if (auto s = ClaimDirectory(out_dir, ManifestWithShard(config)); !s.ok()) return s;
  RemoveTempFiles(out_dir);

  RunReport report;
  std::vector<Unit> pending;
  for (const Unit& u : ShardUnits(config)) {
    ++report.units_total;
    const fs::path path = UnitPath(out_dir, u);
    std::error_code ec;
    if (!fs::exists(path, ec)) {
      pending.push_back(u);
      continue;
    }
    auto rows = LoadUnit(config, path, u);
    if (!rows.ok()) return rows.status();
    ++report.units_skipped;
  }

  ProgressBar progress(report.units_total, report.units_skipped,
                       options.progress ? stderr : nullptr);
  WorkQueue queue(pending.size());
  if (options.counters != nullptr) {
    options.counters->units_total = report.units_total;
    options.counters->units_done = report.units_skipped;
  }
  std::atomic<int> run_count{0};
  std::atomic<int> rerun_count{0};
  const runtime::ServerLog log = [&](const std::string& line) {
    if (options.progress) {
      progress.Print(line);
    } else {
      std::fprintf(stderr, "%s\n", line.c_str());
    }
  };
  const auto work = [&](int worker, WorkQueue& units) {
    auto trial_worker = make_worker(worker);
    if (!trial_worker.ok()) {
      units.Fail(0, trial_worker.status());
      return;
    }
    const runtime::EpisodeCallback on_episode = [&](const EpisodeRecord& r,
                                                    const learning::RefinementReport*) {
      progress.AddSteps(r.steps);
      if (options.counters != nullptr) options.counters->steps += r.steps;
    };
    // Persists one finished unit, or stops the run at its error.
    const auto finish = [&](size_t index, p2p::Result<runtime::TrialResult> result) {
      const Unit& u = pending[index];
      const Arm& arm = config.arms[static_cast<size_t>(u.arm)];
      if (!result.ok()) {
        units.Fail(index, p2p::Status(result.status().code(),
                                      fmt::format("trial {} of agent '{}': {}", u.trial, arm.name,
                                                  result.status().message())));
        return;
      }
      if (!AreEpisodesOneTo(result->episodes, config.episodes)) {
        units.Fail(index, p2p::Status(p2p::StatusCode::kInternal,
                                      fmt::format("trial {} of agent '{}' returned {} episodes, "
                                                  "expected episodes 1 to {} in order",
                                                  u.trial, arm.name, result->episodes.size(),
                                                  config.episodes)));
        return;
      }
      if (!result->events.empty()) {
        std::error_code ec;
        fs::create_directories(out_dir / kEventsDir, ec);
        if (auto s = WriteFileAtomically(EventsPath(out_dir, u),
                                         EventsJson(config, u, result->events).dump(1) + "\n");
            !s.ok()) {
          units.Fail(index, std::move(s));
          return;
        }
      }
      auto status = WriteFileAtomically(
          UnitPath(out_dir, u), FormatCsv(ToRows(config, u, std::move(result).value().episodes)));
      if (!status.ok()) {
        units.Fail(index, std::move(status));
        return;
      }
      ++run_count;
      progress.TrialDone();
      if (options.counters != nullptr) ++options.counters->units_done;
    };
    const runtime::NextTrial next_trial = [&]() -> std::optional<runtime::TrialTask> {
      const std::optional<size_t> next = units.Next();
      if (!next) return std::nullopt;
      const size_t index = *next;
      const Unit& u = pending[index];
      const Arm& arm = config.arms[static_cast<size_t>(u.arm)];
      runtime::TrialSpec spec = MakeTrialSpec(config, arm, u.trial);
      spec.telemetry = options.telemetry;
      if (options.telemetry != nullptr) {
        spec.telemetry_trial = fmt::format("trial/{}/agent/{}/", u.trial, u.arm);
      }
      if (options.recorder) spec.recorder = options.recorder(u.trial, u.arm, spec);
      return runtime::TrialTask{std::move(spec),
                                [&finish, index](p2p::Result<runtime::TrialResult> result) {
                                  finish(index, std::move(result));
                                },
                                fmt::format("trial {} of agent '{}'", u.trial, arm.name)};
    };
    (*trial_worker)->Run(next_trial, on_episode, log);
    rerun_count += (*trial_worker)->reruns();
    if (options.counters != nullptr) options.counters->reruns += (*trial_worker)->reruns();
  };
  RunWorkers(queue, options.jobs, work);
  progress.Finish();
  report.units_run = run_count;
  report.reruns = rerun_count;
  report.steps = progress.steps();
  report.seconds = progress.elapsed_seconds();
  if (const std::optional<p2p::Status> first_error = queue.first_error()) {
    const p2p::Status& s = *first_error;
    return p2p::Status(s.code(), fmt::format("{} ({} of {} trials are done and kept in {}; run "
                                             "the same command again to resume)",
                                             s.message(), report.units_skipped + report.units_run,
                                             report.units_total, out_dir.string()));
  }
  if (auto s = Finalize(config, out_dir, options, report); !s.ok()) return s;
  return report;
}

p2p::Result<RunReport> MergeShards(const std::vector<fs::path>& shard_dirs, const fs::path& out_dir,
                                   const RunOptions& options) {
  if (shard_dirs.empty()) return p2p::InvalidArgument("merge needs at least one directory");
  std::error_code ec;
  for (const auto& dir : shard_dirs) {
    if (fs::exists(out_dir, ec) && fs::equivalent(dir, out_dir, ec)) {
      return p2p::InvalidArgument(fmt::format(
          "the output {} is one of the shards: merge into a new directory", out_dir.string()));
    }
  }
  std::optional<nlohmann::json> common;
  std::optional<ExperimentConfig> config;
  std::map<int, fs::path> shard_of_index;
  int shard_count = 0;
  std::map<std::pair<int, int>, std::vector<TrialRow>> units;  // (trial, arm) -> rows
  for (const auto& dir : shard_dirs) {
    auto text = ReadFile(dir / kManifestFile);
    if (!text.ok()) {
      return p2p::InvalidArgument(fmt::format("{} is not an experiment directory: {}", dir.string(),
                                              text.status().message()));
    }
    auto manifest = nlohmann::json::parse(*text, nullptr, /*allow_exceptions=*/false);
    if (manifest.is_discarded() || !manifest.contains("shard") || !manifest["shard"].is_string()) {
      return p2p::Status(p2p::StatusCode::kDataLoss,
                         fmt::format("{}/{} is not a manifest", dir.string(), kManifestFile));
    }
    auto shard = ParseShard(manifest["shard"].get<std::string>());
    if (!shard.ok()) return shard.status();
    manifest.erase("shard");
    if (!common) {
      common = manifest;
      auto parsed = ConfigFromManifest(manifest);
      if (!parsed.ok()) return parsed.status();
      config = std::move(parsed).value();
      shard_count = shard->count;
    } else if (manifest != *common) {
      return p2p::FailedPrecondition(fmt::format("{} holds a run with other arguments than {}",
                                                 dir.string(), shard_dirs[0].string()));
    }
    if (shard->count != shard_count) {
      return p2p::FailedPrecondition(fmt::format("{} is shard {} but {} is one of {}", dir.string(),
                                                 shard->ToString(), shard_dirs[0].string(),
                                                 shard_count));
    }
    if (!shard_of_index.emplace(shard->index, dir).second) {
      return p2p::FailedPrecondition(
          fmt::format("shard {} is given twice: {} and {}", shard->ToString(),
                      shard_of_index[shard->index].string(), dir.string()));
    }
    auto csv = ReadFile(dir / "trials.csv");
    if (!csv.ok()) {
      return p2p::FailedPrecondition(
          fmt::format("{} has no trials.csv (an unfinished shard? rerun its command to finish it)",
                      dir.string()));
    }
    auto rows = ParseCsv(*csv);
    if (!rows.ok()) {
      return p2p::Status(p2p::StatusCode::kDataLoss,
                         fmt::format("{}/trials.csv: {}", dir.string(), rows.status().message()));
    }
    std::map<std::string, int> arm_index;
    for (size_t a = 0; a < config->arms.size(); ++a) {
      arm_index[config->arms[a].name] = static_cast<int>(a);
    }
    for (TrialRow& row : *rows) {
      const auto it = arm_index.find(row.agent);
      if (it == arm_index.end() || row.trial < 0 || row.trial >= config->trials ||
          !shard->Owns(row.trial)) {
        return p2p::Status(
            p2p::StatusCode::kDataLoss,
            fmt::format("{}/trials.csv has a row of agent '{}' trial {}, not of shard {}",
                        dir.string(), row.agent, row.trial, shard->ToString()));
      }
      units[{row.trial, it->second}].push_back(std::move(row));
    }
  }
  for (int i = 0; i < shard_count; ++i) {
    if (!shard_of_index.contains(i)) {
      return p2p::FailedPrecondition(fmt::format(
          "shard {}/{} is missing: merge needs all {} shards", i, shard_count, shard_count));
    }
  }

  config->shard = Shard{};
  if (auto s = ClaimDirectory(out_dir, ManifestWithShard(*config)); !s.ok()) return s;
  RemoveTempFiles(out_dir);
  RunReport report;
  for (const Unit& u : ShardUnits(*config)) {
    ++report.units_total;
    const auto it = units.find({u.trial, u.arm});
    if (it == units.end()) {
      return p2p::FailedPrecondition(fmt::format(
          "shard {} lacks trial {} of agent '{}' (an unfinished shard? rerun its command)",
          shard_of_index[u.trial % shard_count].string(), u.trial,
          config->arms[static_cast<size_t>(u.arm)].name));
    }
    if (auto s = ValidateUnitRows(*config, u, it->second, "merged rows"); !s.ok()) return s;
    const fs::path& shard_dir = shard_of_index[u.trial % shard_count];
    if (fs::exists(EventsPath(shard_dir, u), ec)) {
      auto events = ReadFile(EventsPath(shard_dir, u));
      if (!events.ok()) return events.status();
      fs::create_directories(out_dir / kEventsDir, ec);
      if (auto s = WriteFileAtomically(EventsPath(out_dir, u), *events); !s.ok()) return s;
    }
    if (auto s = WriteFileAtomically(UnitPath(out_dir, u), FormatCsv(it->second)); !s.ok()) {
      return s;
    }
    ++report.units_skipped;
  }
  if (auto s = Finalize(*config, out_dir, options, report); !s.ok()) return s;
  return report;
}

}  // namespace bootstrap::experiment
