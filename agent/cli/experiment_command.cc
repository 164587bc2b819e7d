// bootstrap-agent experiment fig5|fig6-loi|fig6-tiles|refinement-readings|robustness|iteration and
// bootstrap-agent merge: the paper's evaluation and the experiments beyond it
// (docs/experiments.md) over runtime::RunTrial, one client per worker thread running --batch
// trials interleaved on it (runtime::InterleavedTrialWorker), the workers spread over the
// --server endpoints (worker w uses server w mod n; none = the embedded server); a worker
// that loses its server waits for it or the next one (--server-wait) and reruns its trials
// in flight there (agent/cli/failover.h), and so do the steps around the trials (fig6-loi's
// probe world, reading the world config, robustness's perception survey). The scheduling,
// seeding and persistence are in agent/experiment, the statistics and plots in agent/analysis;
// this file only wires them to the command line and the servers.

#include <algorithm>
#include <memory>
#include <sstream>
#include <string>
#include <thread>

#include <fmt/format.h>
#include <google/protobuf/util/json_util.h>

#include "agent/analysis/atomic_file.h"
#include "agent/analysis/trial_table.h"
#include "agent/cli/commands.h"
#include "agent/cli/dataset_recording.h"
#include "agent/cli/experiment_metrics.h"
#include "agent/cli/failover.h"
#include "agent/cli/server_pool.h"
#include "agent/experiment/experiment_runner.h"
#include "agent/experiment/experiment_summary.h"
#include "agent/experiment/iteration_summary.h"
#include "agent/experiment/landmark_report.h"
#include "agent/experiment/perception_survey.h"
#include "agent/learning/derived_variables.h"
#include "agent/perception/learning_period.h"
#include "agent/runtime/client_world.h"
#include "agent/runtime/interleaved_trial_worker.h"
#include "agent/runtime/trial.h"
#include "agent/runtime/world_channel.h"
#include "agent/telemetry/telemetry_publisher.h"
#include "client/flags/number_checks.h"
#include "pong/common/rng.h"

namespace bootstrap::cli {
namespace {

namespace fs = std::filesystem;

struct ExperimentOptions {
  std::string experiment;
  std::vector<std::string> servers;
  CurveKeyFiles key_files;
  pong::server::EmbeddedTransport embedded_transport = pong::server::EmbeddedTransport::kInProcess;
  int trials = 0;    // 0 = the paper's
  int episodes = 0;  // 0 = the paper's
  uint64_t seed = 1;
  int jobs = 0;   // 0 = one per core embedded, two per core with --server
  int batch = 0;  // 0 = DefaultBatch
  FramesChoice frames = FramesChoice::kAuto;
  double server_wait = kDefaultServerWaitSeconds;
  std::string out;
  std::string shard = "0/1";
  std::vector<std::string> variables;
  bool no_plots = false;
  bool no_progress = false;
  std::string telemetry;  // --telemetry: the PUB endpoint of agent/telemetry, empty = none
  MetricsFlags metrics;
  DatasetFlags dataset;  // --record-dataset
};

struct MergeOptions {
  std::vector<std::string> dirs;
  std::string out;
  bool no_plots = false;
};

// --batch's default: against --server endpoints 64 trials a connection, enough for a tick's round
// trip to be a small part of its work; embedded, where a tick costs no system call, 16, so that
// the trials' and their worlds' state a tick touches stays in the caches (docs/PERFORMANCE.md).
// At most an even share of the shard's units per job, so that every job gets some of a small run.
int DefaultBatch(const experiment::ExperimentConfig& config, int jobs, bool embedded) {
  const int batch = embedded ? 16 : 64;
  const int units = config.shard.OwnedTrials(config.trials) * static_cast<int>(config.arms.size());
  return std::clamp((units + jobs - 1) / jobs, 1, batch);
}

// The effective world configuration of `overrides` on `servers`, from a world created and
// closed at once, as JSON for the manifest and summary.
p2p::Result<nlohmann::json> EffectiveWorldConfig(runtime::ServerFailover& servers,
                                                 const pong::v1::WorldConfig& overrides,
                                                 uint64_t seed, const runtime::ServerLog& log) {
  pong::v1::WorldConfig config;
  auto s = runtime::RunWithFailover(
      servers, "reading the world config",
      [&](pong::client::Client& client) {
        auto spec = client.CreateWorld(overrides, seed);
        if (!spec.ok()) return spec.status();
        (void)client.CloseWorld(spec->world_id());
        config = spec->config();
        return p2p::Status::Ok();
      },
      log);
  if (!s.ok()) return s;
  std::string json;
  google::protobuf::util::JsonPrintOptions print;
  print.preserve_proto_field_names = true;
  print.always_print_primitive_fields = true;
  if (!google::protobuf::util::MessageToJsonString(config, &json, print).ok()) {
    return p2p::Status(p2p::StatusCode::kInternal, "the world config does not print as JSON");
  }
  nlohmann::json parsed = nlohmann::json::parse(json);
  // A world without scheduled changes, or whose every hit scores, reads as before those
  // fields existed.
  if (config.changes_size() == 0) parsed.erase("changes");
  if (config.centre_band() == 0) parsed.erase("centre_band");
  return parsed;
}

// fig6-loi's agents are the derived variables (DERIV and DIFF, Table II) of whatever surface
// variables perception discovers: one learning period on a probe world, seeded from the root
// seed, finds them (a fraction of a second). --variables overrides this.
p2p::Result<std::vector<learning::Variable>> DiscoverDerivedVariables(
    runtime::ServerFailover& servers, const pong::v1::WorldConfig& overrides, uint64_t seed,
    const runtime::ServerLog& log) {
  std::vector<std::string> surface;
  auto s = runtime::RunWithFailover(
      servers, "the probe world's learning period",
      [&](pong::client::Client& client) {
        auto spec = client.CreateWorld(overrides, p2p::DeriveSeed(seed, "probe/world"));
        if (!spec.ok()) return spec.status();
        p2p::Rng rng(p2p::DeriveSeed(seed, "probe/agent"));
        runtime::LockStepChannel steps(client);
        runtime::WorldChannel channel(steps, client.endpoint());
        runtime::ClientWorld pixels(channel, spec->world_id());
        auto perceiver = perception::LearnPerception(pixels, rng);
        // A lost server has no world to close, and waiting for its reply would only delay the
        // rerun.
        if (perceiver.ok() || !runtime::LostServer(perceiver.status())) {
          (void)client.CloseWorld(spec->world_id());
        }
        if (!perceiver.ok()) return perceiver.status();
        surface = (*perceiver)->surface_variable_names();
        return p2p::Status::Ok();
      },
      log);
  if (!s.ok()) return s;
  return learning::DerivedVariables(surface).variables();
}

// The steps before the trials, on server 0, each run again after a lost server as the trials
// are: fig6-loi's variables (unless `variables` names them), then the effective world config.
// A server 0 that does not answer at all is an error at once (a wrong --server).
p2p::Result<experiment::ExperimentConfig> PrepareConfig(const ServerPool& pool,
                                                        const ExperimentOptions& opts,
                                                        experiment::ExperimentKind kind,
                                                        std::vector<learning::Variable> variables,
                                                        const runtime::ServerLog& log) {
  auto shard = experiment::ParseShard(opts.shard);
  if (!shard.ok()) return shard.status();
  auto servers =
      ConnectWithFailover(pool, 0, "bootstrap-agent experiment (set-up)", opts.server_wait);
  if (!servers.ok()) return servers.status();
  if (variables.empty() && kind == experiment::ExperimentKind::kFig6Loi) {
    auto found = DiscoverDerivedVariables(*servers, {}, opts.seed, log);
    if (!found.ok()) return found.status();
    variables = *std::move(found);
  }
  experiment::ExperimentConfig config = experiment::DefaultConfig(kind, variables);
  if (opts.trials > 0) config.trials = opts.trials;
  if (opts.episodes > 0) config.episodes = opts.episodes;
  config.seed = opts.seed;
  config.shard = *shard;
  config.frames = pool.Encoding(opts.frames, &servers->client().server_info());
  auto world_config = EffectiveWorldConfig(*servers, runtime::ToProto(config.world_overrides),
                                           experiment::TrialWorldSeed(config.seed, 0), log);
  if (!world_config.ok()) return world_config.status();
  config.world_config = std::move(world_config).value();
  return config;
}

// For the experiments with settings (refinement-readings, robustness): adds summary.json's
// "settings" rows (experiment_summary.h), with robustness's perception survey, and rewrites
// summary.json. `survey_dirs` are shard directories whose survey records a merge copies;
// `connect` (when set) surveys the trials not recorded yet, its server lines on `log`.
p2p::Status AddSettings(const experiment::ExperimentConfig& config, const fs::path& out,
                        const std::vector<fs::path>& survey_dirs,
                        const experiment::ConnectFunction& connect, int jobs,
                        const runtime::ServerLog& log, nlohmann::json& summary) {
  if (experiment::Settings(config).empty()) return p2p::Status::Ok();
  nlohmann::json survey = nlohmann::json::object();
  if (config.kind == experiment::ExperimentKind::kRobustness) {
    if (!survey_dirs.empty()) {
      if (auto s = experiment::CopySurvey(survey_dirs, out); !s.ok()) return s;
    }
    if (connect) {
      if (auto s = experiment::SurveyPerception(config, out, connect, jobs, log); !s.ok()) return s;
    }
    auto found = experiment::SummarizeSurvey(config, out);
    if (!found.ok()) return found.status();
    survey = std::move(found).value();
  }
  summary["settings"] = experiment::SettingRows(config, summary, survey);
  if (config.kind == experiment::ExperimentKind::kLandmarks ||
      config.kind == experiment::ExperimentKind::kIteration) {
    auto csv = analysis::ReadFile(out / "trials.csv");
    if (!csv.ok()) return csv.status();
    auto rows = analysis::ParseCsv(*csv);
    if (!rows.ok()) return rows.status();
    if (config.kind == experiment::ExperimentKind::kLandmarks) {
      const nlohmann::json landmarks = experiment::LandmarkReport(config, *rows);
      if (auto s = analysis::WriteFileAtomically(out / "landmarks.json", landmarks.dump(2) + "\n");
          !s.ok()) {
        return s;
      }
      for (auto& row : summary["settings"]) {
        const std::string arm = row["learned"]["agent"].get<std::string>();
        if (landmarks.contains(arm)) row["landmarks"] = landmarks[arm]["variables"];
      }
    } else {
      nlohmann::json events = nlohmann::json::array();
      if (auto text = analysis::ReadFile(out / "events.jsonl"); text.ok()) {
        std::istringstream lines(*text);
        for (std::string line; std::getline(lines, line);) {
          if (!line.empty()) events.push_back(nlohmann::json::parse(line));
        }
      }
      summary["iteration"] = experiment::IterationRows(config, *rows, events);
    }
  }
  return analysis::WriteFileAtomically(out / "summary.json", summary.dump(2) + "\n");
}

// One line per setting: each role's mean hits over all episodes and cap count, the
// perception survey's 3-object count.
void PrintSettings(const nlohmann::json& summary) {
  if (!summary.contains("settings")) return;
  for (const auto& row : summary["settings"]) {
    std::string line = fmt::format("  {:<15}", row["setting"].get<std::string>());
    for (const std::string role :
         {"full", "loi", "loo", "fixed", "learned", "iterating", "one-shot", "scratch", "truth"}) {
      if (!row.contains(role)) continue;
      const auto& a = row[role];
      line += fmt::format(
          "  {} {:.2f} [{:.2f}, {:.2f}] cap {}/{}", role, a["mean_hits_all_episodes"].get<double>(),
          a["ci95_all_episodes"][0].get<double>(), a["ci95_all_episodes"][1].get<double>(),
          a["trials_reaching_cap"].get<int>(), a["trials"].get<int>());
    }
    if (row.contains("perception")) {
      line +=
          fmt::format("  3 objects in {}/{} trials", row["perception"]["three_objects"].get<int>(),
                      row["perception"]["trials"].get<int>());
    }
    fmt::print("{}\n", line);
  }
  if (!summary.contains("iteration")) return;
  const auto value = [](const nlohmann::json& j) {
    return j["mean"].is_null() ? std::string("-") : fmt::format("{:.2f}", j["mean"].get<double>());
  };
  for (const auto& row : summary["iteration"]) {
    for (const std::string role : {"iterating", "one-shot", "scratch", "truth"}) {
      if (!row.contains(role)) continue;
      const auto& a = row[role];
      fmt::print(
          "  {:<24} hits before {} after {}; recovered in {} trials after {} episodes; noticed "
          "in {} trials after {} frames; kept {} added {} variables\n",
          a["agent"].get<std::string>(), value(a["mean_hits_before"]), value(a["mean_hits_after"]),
          a["episodes_until_recovered"]["n"].get<int>(), value(a["episodes_until_recovered"]),
          a["frames_until_noticed"]["n"].get<int>(), value(a["frames_until_noticed"]),
          value(a["variables_kept"]), value(a["variables_added"]));
    }
  }
}

// Prints the agents' means and the paper's comparisons of a finished run.
void PrintSummary(const experiment::RunReport& report, const fs::path& out) {
  const auto& summary = report.summary;
  for (const auto& name : summary["agent_order"]) {
    const auto& a = summary["agents"][name.get<std::string>()];
    fmt::print("  {:<14} mean hits {:7.2f} [{:.2f}, {:.2f}]  trials reaching the cap {}/{}\n",
               name.get<std::string>(), a["mean_hits_all_episodes"].get<double>(),
               a["ci95_all_episodes"][0].get<double>(), a["ci95_all_episodes"][1].get<double>(),
               a["trials_reaching_cap"].get<int>(), a["trials"].get<int>());
  }
  const auto p_text = [](const nlohmann::json& p) {
    return p.is_null() ? std::string("n/a") : fmt::format("{:.3g}", p.get<double>());
  };
  for (const auto& c : summary["comparisons"]) {
    const auto& paired = c["paired"];
    fmt::print("  {:<40} {:7.2f} vs {:7.2f}  Welch p = {} ({}), paired p = {}\n",
               c["claim"].get<std::string>(), c["mean_better"].get<double>(),
               c["mean_worse"].get<double>(), p_text(c["p_one_sided"]),
               c["significant"].get<bool>() ? "significant" : "not significant",
               paired.is_null() ? "n/a" : p_text(paired["p_one_sided"]));
  }
  fmt::print("results in {}: trials.csv, summary.json", out.string());
  for (const auto& png : report.plots) fmt::print(", {}", png.filename().string());
  fmt::print("\n");
  PrintSettings(summary);
}

int RunExperimentCommand(const ExperimentOptions& opts) {
  auto kind = experiment::ParseExperimentKind(opts.experiment);
  if (!kind.ok()) return Fail(kind.status());
  auto pool = ServerPool::Open(opts.servers, opts.key_files, 5000, opts.embedded_transport,
                               *kind == experiment::ExperimentKind::kIteration);
  if (!pool.ok()) return Fail(pool.status());
  std::vector<learning::Variable> variables;
  for (const std::string& text : opts.variables) {
    auto variable = learning::ParseVariable(text);
    if (!variable.ok()) return Fail(variable.status());
    variables.push_back(std::move(variable).value());
  }
  const runtime::ServerLog log = StderrServerLog();
  auto prepared = PrepareConfig(*pool, opts, *kind, std::move(variables), log);
  if (!prepared.ok()) return Fail(prepared.status());
  const experiment::ExperimentConfig& config = *prepared;

  experiment::RunOptions run;
  // A worker waits for each tick's reply. Against --server endpoints two workers a core keep
  // the cores busy meanwhile (docs/PERFORMANCE.md); the embedded server shares the cores.
  const int cores = std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  run.jobs = opts.jobs > 0 ? opts.jobs : (opts.servers.empty() ? cores : 2 * cores);
  run.progress = !opts.no_progress;
  experiment::RunCounters counters;
  run.counters = &counters;
  auto metrics =
      ExperimentMetrics::Serve(opts.metrics, counters, experiment::ExperimentKindName(*kind));
  if (!metrics.ok()) return Fail(metrics.status());
  if (*metrics) fmt::print("metrics at {}\n", (*metrics)->url());
  run.plots = !opts.no_plots;
  std::unique_ptr<telemetry::TelemetryPublisher> publisher;
  if (!opts.telemetry.empty()) {
    auto bound = telemetry::TelemetryPublisher::Bind(opts.telemetry);
    if (!bound.ok()) return Fail(bound.status());
    publisher = std::move(bound).value();
    run.telemetry = publisher.get();
    fmt::print(stderr, "bootstrap-agent: telemetry on {}\n", publisher->endpoint());
  }
  auto recording = ExperimentRecording::Open(opts.dataset, experiment::ExperimentKindName(*kind),
                                             static_cast<int>(config.arms.size()));
  if (!recording.ok()) return Fail(recording.status());
  if (*recording) {
    run.recorder = [&recording](int trial, int arm, const runtime::TrialSpec& spec) {
      return (*recording)->Unit(trial, arm, spec);
    };
  }
  const ServerPool& servers = *pool;
  runtime::InterleaveOptions interleave;
  interleave.trials =
      opts.batch > 0 ? opts.batch : DefaultBatch(config, run.jobs, opts.servers.empty());
  const double server_wait = opts.server_wait;
  const experiment::WorkerFactory workers =
      [&servers, interleave, server_wait,
       &log](int w) -> p2p::Result<std::unique_ptr<runtime::TrialWorker>> {
    auto failover = ConnectWithFailover(servers, static_cast<size_t>(w) % servers.size(),
                                        fmt::format("bootstrap-agent experiment worker {}", w),
                                        server_wait, AbsentServer::kWait, log);
    if (!failover.ok()) return failover.status();
    return std::unique_ptr<runtime::TrialWorker>(
        std::make_unique<runtime::InterleavedTrialWorker>(std::move(failover).value(), interleave));
  };
  const fs::path out = opts.out.empty()
                           ? fs::path("results") / experiment::ExperimentKindName(*kind)
                           : fs::path(opts.out);
  fmt::print(
      "{} on {} server(s), {} trials x {} episodes of {} agent(s), seed {}, shard {}, "
      "{} job(s) x {} interleaved trial(s) -> {}\n",
      experiment::ExperimentKindName(*kind), servers.size(), config.trials, config.episodes,
      config.arms.size(), config.seed, config.shard.ToString(), run.jobs, interleave.trials,
      out.string());
  std::fflush(stdout);
  auto report = experiment::RunExperiment(config, out, workers, run);
  if (!report.ok()) return Fail(report.status());
  if (*recording) {
    auto dataset = (*recording)->Finish(config, report->units_run);
    if (!dataset.ok()) return Fail(dataset.status());
    fmt::print("dataset {}\n", *dataset);
  }
  const experiment::ConnectFunction connect = [&servers, server_wait, &log](int w) {
    return ConnectWithFailover(servers, static_cast<size_t>(w) % servers.size(),
                               fmt::format("bootstrap-agent experiment perception survey {}", w),
                               server_wait, AbsentServer::kWait, log);
  };
  if (auto s = AddSettings(config, out, {}, connect, run.jobs, log, report->summary); !s.ok()) {
    return Fail(s);
  }
  const double rate =
      report->seconds > 0 ? static_cast<double>(report->steps) / report->seconds : 0;
  // The reruns are named only when there were some: an undisturbed run's line stays as short.
  const std::string reruns =
      report->reruns > 0 ? fmt::format(", {} rerun after a lost server", report->reruns) : "";
  fmt::print("{} trials ({} resumed, {} run{}) in {:.1f} s: {} episode steps, {:.0f} steps/s\n",
             report->units_total, report->units_skipped, report->units_run, reruns, report->seconds,
             report->steps, rate);
  PrintSummary(*report, out);
  return 0;
}

int RunMergeCommand(const MergeOptions& opts) {
  std::vector<fs::path> dirs(opts.dirs.begin(), opts.dirs.end());
  experiment::RunOptions run;
  run.progress = false;
  run.plots = !opts.no_plots;
  auto report = experiment::MergeShards(dirs, opts.out, run);
  if (!report.ok()) return Fail(report.status());
  auto text = analysis::ReadFile(fs::path(opts.out) / "experiment.json");
  if (!text.ok()) return Fail(text.status());
  auto manifest = nlohmann::json::parse(*text, nullptr, /*allow_exceptions=*/false);
  if (manifest.is_discarded()) return Fail(p2p::Status(p2p::StatusCode::kDataLoss, "bad manifest"));
  manifest.erase("shard");
  auto config = experiment::ConfigFromManifest(manifest);
  if (!config.ok()) return Fail(config.status());
  if (auto s = AddSettings(*config, opts.out, dirs, {}, 1, {}, report->summary); !s.ok()) {
    return Fail(s);
  }
  fmt::print("merged {} shard(s), {} trials, into {}\n", dirs.size(), report->units_total,
             opts.out);
  PrintSummary(*report, opts.out);
  return 0;
}

}  // namespace

void AddExperimentCommand(CLI::App& app) {
  auto opts = std::make_shared<ExperimentOptions>();
  auto* cmd = app.add_subcommand(
      "experiment",
      "Reproduce a figure of the paper, or run an experiment beyond it: many seeded trials, "
      "trials.csv, summary.json with confidence intervals and Welch's t-tests, PNG plots. "
      "Resumable (rerun the same command) and shardable (--shard, then merge)");
  cmd->add_option("experiment", opts->experiment,
                  "fig5, fig6-loi or fig6-tiles (the paper's figures); refinement-readings "
                  "(fig5's full, loi and loo under each reading of refinement: default, "
                  "loo-full, eval-1, eval-counted, reset, redundant-0.95); robustness (full and "
                  "loi over world variants: clean, noise-0.001, noise-0.003, noise-0.01, "
                  "english-0.5, random-x, small-150x100, large-450x300, large-600x400, "
                  "paddles-15, paddles-60, with Table I as perceived in each); landmarks (fixed "
                  "vs learned landmarks on the default world and on the centre band); iteration "
                  "(iterating, one-shot, scratch and truth agents over worlds that change at "
                  "episode 15: second-puck, obstacle, paddles-50, with every decision in "
                  "events.jsonl)")
      ->required()
      ->check(CLI::IsMember({"fig5", "fig6-loi", "fig6-tiles", "refinement-readings", "robustness",
                             "landmarks", "iteration"}));
  cmd->add_option("--server", opts->servers,
                  "pong-server endpoint (repeatable: workers are spread over them; none = "
                  "embedded server)");
  AddCurveKeyFlags(*cmd, opts->key_files);
  AddServerWaitFlag(*cmd, opts->server_wait);
  AddEmbeddedTransportFlag(*cmd, opts->embedded_transport);
  AddFramesFlag(*cmd, opts->frames);
  cmd->add_option("--trials", opts->trials,
                  "Trials per agent (default: the paper's, fig5 200, fig6-loi 50, fig6-tiles 50; "
                  "refinement-readings 200, robustness 50, landmarks 50, iteration 50)")
      ->check(pong::client::WholeAtLeast(1));
  cmd->add_option("--episodes", opts->episodes,
                  "Episodes per trial (default: the paper's, fig5 30, fig6-loi 40, fig6-tiles 10; "
                  "refinement-readings, robustness and landmarks 30, iteration 40)")
      ->check(pong::client::WholeAtLeast(1));
  cmd->add_option("--seed", opts->seed,
                  "Root seed: trial k runs with world seed DeriveSeed(seed, \"world\", k) and "
                  "agent seed DeriveSeed(seed, \"agent\", k)")
      ->capture_default_str()
      ->check(pong::client::UnsignedWhole());
  cmd->add_option("--jobs,-j", opts->jobs,
                  "Worker threads, each with its own connection (default: one per core, two per "
                  "core with --server)")
      ->check(pong::client::WholeAtLeast(1));
  cmd->add_option("--batch", opts->batch,
                  "Trials each job interleaves on its connection: their Reset/Step calls go to "
                  "the server together, one batch per tick (1 = lock-step, one trial at a "
                  "time; default: 64 with --server, 16 embedded, or an even share of the trials "
                  "per job when that is fewer). Results do not depend on it")
      ->check(pong::client::WholeAtLeast(1));
  cmd->add_option("--out", opts->out, "Output directory (default: results/<experiment>)");
  cmd->add_option("--shard", opts->shard,
                  "Run only shard i of n (trials k with k mod n = i), e.g. 0/2 and 1/2 on two "
                  "machines; combine with `bootstrap-agent merge`")
      ->capture_default_str();
  cmd->add_option("--variables", opts->variables,
                  "fig6-loi: the qualitative variables to test alone (default: DERIV and DIFF of "
                  "the surface variables perception discovers, the 10 of Table II)");
  cmd->add_flag("--no-plots", opts->no_plots, "Do not draw the PNG figures");
  cmd->add_flag("--no-progress", opts->no_progress, "No progress bar on stderr");
  cmd->add_option("--telemetry", opts->telemetry,
                  "Publish what every trial perceives on this ZeroMQ PUB endpoint, on the topics "
                  "world/<id>/ and trial/<k>/agent/<a>/ (pong.telemetry.v1; pong-web "
                  "--telemetry shows it)");
  AddMetricsFlags(*cmd, opts->metrics);
  AddDatasetFlags(*cmd, opts->dataset);
  cmd->callback([opts] { throw CLI::RuntimeError(RunExperimentCommand(*opts)); });
}

void AddMergeCommand(CLI::App& app) {
  auto opts = std::make_shared<MergeOptions>();
  auto* cmd = app.add_subcommand(
      "merge",
      "Combine the shard directories of one experiment (run with --shard i/n) into one result, "
      "the same as an unsharded run");
  cmd->add_option("dirs", opts->dirs, "The shard directories (all n of them)")->required();
  cmd->add_option("--out", opts->out, "Output directory for the merged result")->required();
  cmd->add_flag("--no-plots", opts->no_plots, "Do not draw the PNG figures");
  cmd->callback([opts] { throw CLI::RuntimeError(RunMergeCommand(*opts)); });
}

}  // namespace bootstrap::cli
