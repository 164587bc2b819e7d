// bootstrap-agent train: one trial of any agent kind (runtime::RunTrial), one line per
// episode, optionally written to a CSV file.
//
// Seeds: the world's seed is p2p::DeriveSeed(--seed, "world") and the agent's
// p2p::DeriveSeed(--seed, "agent") (from which RunTrial derives its "perception" and "policy"
// streams). `bootstrap-agent random` is `train --agent random` with its own defaults.
//
// A lost server (runtime::LostServer) reruns the training run from its seeds once a server
// answers (--server-wait, agent/cli/failover.h; runtime::RunWithFailover, which also reruns
// experiment's steps around the trials): the rerun replays the episodes already
// shown, which are checked against them and not shown or written again, so the output reads
// as one run. Weights are saved only at the end of the run that completes.

#include <cstdio>
#include <fstream>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "agent/cli/commands.h"
#include "agent/cli/dataset_recording.h"
#include "agent/cli/failover.h"
#include "agent/cli/server_pool.h"
#include "agent/experiment/experiment_config.h"
#include "agent/runtime/trial.h"
#include "agent/telemetry/telemetry_publisher.h"
#include "client/flags/number_checks.h"
#include "pong/common/rng.h"

namespace bootstrap::cli {
namespace {

struct TrainOptions {
  std::vector<std::string> servers;
  std::string telemetry;  // --telemetry: the PUB endpoint of agent/telemetry, empty = none
  CurveKeyFiles key_files;
  std::string agent = "full";
  std::string variable;
  int episodes = 30;
  uint64_t seed = 1;
  int evaluation_episodes = learning::RefinementConfig{}.evaluation_episodes;
  std::string loo_baseline = "refined";
  bool evaluation_counts = false;
  bool reset_weights = false;
  double redundancy_share = 0;
  std::string csv;
  std::string events;  // --events: the trial's events as JSON lines, empty = none
  std::string change;  // --change: a change of experiment iteration, empty = none
  int change_episode = experiment::kIterationChangeEpisode;
  std::string load_weights;
  std::string save_weights;
  double server_wait = kDefaultServerWaitSeconds;
  FramesChoice frames = FramesChoice::kAuto;
  DatasetFlags dataset;
};

std::string JoinVariables(const std::vector<std::string>& variables) {
  std::string joined;
  for (const auto& v : variables) {
    if (!joined.empty()) joined += ';';
    joined += v;
  }
  return joined;
}

// RFC 4180 quoting, only when needed (variable names have spaces but no commas).
std::string CsvField(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string quoted = "\"";
  for (char c : s) {
    if (c == '"') quoted += '"';
    quoted += c;
  }
  return quoted + "\"";
}

void PrintRefinement(const learning::RefinementReport& report, int episode) {
  fmt::print("refinement ({}) after episode {}: {} evaluation episodes\n",
             learning::RefinementMethodName(report.method), episode, report.evaluation_episodes);
  if (!report.base.empty()) {
    fmt::print("  from the kept set {}: mean hits {:.2f} alone{}\n", JoinVariables(report.base),
               report.base_mean_hits,
               report.contributions.empty() ? ", the threshold: kept as it is" : "");
  }
  for (const auto& c : report.contributions) {
    fmt::print("  {:<12} mean hits {:>7.2f}  {}\n", c.variable, c.mean_hits,
               c.kept ? "kept" : "removed");
  }
  if (report.kept_all_fallback) fmt::print("  every variable would go: all kept\n");
  for (const auto& v : report.redundant) fmt::print("  {:<12} redundant: removed\n", v);
}

// An event of representation iteration or of the landmark learner, on one line.
void PrintEvent(const runtime::TrialEvent& e) {
  // A change is the experimenter's act at the episode's start; the agent's decisions come
  // at a step of the episode, or after it.
  const std::string when = e.step >= 0 ? fmt::format("episode {}, step {}", e.episode, e.step)
                           : e.kind == "world-changed" ? fmt::format("episode {}", e.episode)
                                                       : fmt::format("after episode {}", e.episode);
  fmt::print("  {}: {}: {}\n", when, e.kind, e.what);
  if (e.kind == "refined") fmt::print("    kept: {}\n", JoinVariables(e.kept));
}

nlohmann::json EventJson(const runtime::TrialEvent& e) {
  return {{"episode", e.episode}, {"step", e.step},
          {"kind", e.kind},       {"frames_since_change", e.frames_since_change},
          {"what", e.what},       {"kept", e.kept},
          {"added", e.added},     {"dropped", e.dropped}};
}

// Runs the training run of `spec` on `servers` through runtime::RunWithFailover: a lost server
// reruns it from its seeds (`seed`, the root one, named in the log) on the server that answers.
// `seen` counts the episodes of the current run and is reset at each start; `shown` holds the
// episodes shown by earlier runs, which a rerun replays (on_episode checks them). With a
// `dataset`, every Reset and Step is recorded there (dataset_recording.h); a rerun records
// from the first episode not yet written. `events` gets the trial's events (runtime::TrialEvent)
// of the run that completes.
p2p::Status RunTrainingWithFailover(runtime::ServerFailover& servers,
                                    const runtime::TrialSpec& spec, uint64_t seed,
                                    const std::vector<EpisodeRecord>& shown, size_t& seen,
                                    const runtime::EpisodeCallback& on_episode,
                                    pong::dataset::DatasetWriter* dataset,
                                    std::vector<runtime::TrialEvent>& events) {
  const runtime::ServerLog log = StderrServerLog();
  bool first = true;
  return runtime::RunWithFailover(
      servers, "the training run",
      [&](pong::client::Client& client) {
        if (!std::exchange(first, false)) {
          log(
              fmt::format("the training run reruns from seed {}: its {} episodes shown so far "
                          "are replayed, not shown again",
                          seed, shown.size()));
        }
        seen = 0;
        if (dataset == nullptr) {
          auto result = runtime::RunTrial(client, spec, on_episode);
          if (result.ok()) events = std::move(result->events);
          return result.status();
        }
        dataset->DiscardEpisode();
        runtime::LockStepChannel lock_step(client);
        RecordingChannel recording(lock_step, *dataset, TrialOrigin(spec, 0),
                                   dataset->total_episodes());
        runtime::TrialSpec recorded = spec;
        recorded.perceived = &recording;
        auto result = runtime::RunTrial(
            client, recording, recorded,
            [&](const EpisodeRecord& r, const learning::RefinementReport* report) {
              recording.Tag(r);
              on_episode(r, report);
            });
        if (result.ok()) events = std::move(result->events);
        p2p::Status s = result.status();
        if (s.ok()) s = recording.status();
        if (s.ok()) s = dataset->Finish();
        return s;
      },
      log);
}

int RunTrain(const TrainOptions& opts) {
  auto kind = runtime::ParseAgentKind(opts.agent);
  if (!kind.ok()) return Fail(kind.status().message());
  runtime::TrialSpec spec;
  spec.kind = *kind;
  spec.episodes = opts.episodes;
  spec.world_seed = p2p::DeriveSeed(opts.seed, "world");
  spec.agent_seed = p2p::DeriveSeed(opts.seed, "agent");
  if (!opts.variable.empty()) {
    auto variable = learning::ParseVariable(opts.variable);
    if (!variable.ok()) return Fail("--variable: " + variable.status().message());
    spec.variable = std::move(variable).value();
  }
  spec.refinement.evaluation_episodes = opts.evaluation_episodes;
  spec.refinement.leave_one_out_baseline = opts.loo_baseline == "full"
                                               ? learning::LeaveOneOutBaseline::kFull
                                               : learning::LeaveOneOutBaseline::kRefined;
  spec.refinement.evaluation_counts_as_episodes = opts.evaluation_counts;
  spec.refinement.reset_weights = opts.reset_weights;
  spec.refinement.redundancy_share = opts.redundancy_share;
  spec.load_weights = opts.load_weights;
  spec.save_weights = opts.save_weights;
  if (spec.kind == runtime::AgentKind::kSingleVariable && !spec.variable) {
    return Fail("--agent single needs --variable NAME, e.g. --variable \"y_l - y_p\"");
  }
  if (spec.kind == runtime::AgentKind::kTruth) {
    return Fail(
        "--agent truth reads ground truth and runs only in `experiment iteration`; the agents "
        "that learn from pixels are the others of --agent");
  }
  if (!opts.change.empty()) {
    for (const experiment::WorldChange& change : experiment::WorldChanges()) {
      if (change.name != opts.change) continue;
      spec.change = change.change;
      spec.change->set_episode(static_cast<uint32_t>(opts.change_episode));
    }
  }

  std::unique_ptr<telemetry::TelemetryPublisher> publisher;
  if (!opts.telemetry.empty()) {
    auto bound = telemetry::TelemetryPublisher::Bind(opts.telemetry);
    if (!bound.ok()) return Fail(bound.status().message());
    publisher = std::move(bound).value();
    spec.telemetry = publisher.get();
    fmt::print(stderr, "bootstrap-agent: telemetry on {}\n", publisher->endpoint());
  }

  std::ofstream csv;
  if (!opts.csv.empty()) {
    csv.open(opts.csv);
    if (!csv) return Fail("cannot open '" + opts.csv + "' for writing");
    csv << "episode,hits,steps,return,variables\n";
  }
  auto dataset = OpenDataset(opts.dataset, opts.agent, "bootstrap-agent train");
  if (!dataset.ok()) return Fail(dataset.status().message());
  auto pool = ServerPool::Open(opts.servers, opts.key_files);
  if (!pool.ok()) return Fail(pool.status().message());
  auto servers = ConnectWithFailover(*pool, 0, "bootstrap-agent train", opts.server_wait);
  if (!servers.ok()) return Fail(servers.status().message());
  spec.frames = pool->Encoding(opts.frames, &servers->client().server_info());

  fmt::print("{} agent on {}, {} episodes, seed {}\n", runtime::AgentKindName(spec.kind),
             pool->endpoint(0), spec.episodes, opts.seed);
  fmt::print("{:>7} {:>5} {:>6} {:>7}  {}\n", "episode", "hits", "steps", "return", "variables");
  std::vector<EpisodeRecord> shown;   // every episode shown so far, by every run
  size_t seen = 0;                    // episodes of the current run
  std::optional<int> replay_differs;  // the first replayed episode unlike the one shown
  const auto on_episode = [&](const EpisodeRecord& r,
                              const learning::RefinementReport* refinement) {
    if (seen++ < shown.size()) {
      if (!(r == shown[seen - 1]) && !replay_differs) replay_differs = r.episode;
      return;
    }
    shown.push_back(r);
    const std::string variables = JoinVariables(r.variables);
    fmt::print("{:>7} {:>5} {:>6} {:>7}  {}\n", r.episode, r.hits, r.steps, r.episode_return,
               variables.empty() ? "-" : variables);
    if (csv.is_open()) {
      csv << r.episode << ',' << r.hits << ',' << r.steps << ',' << r.episode_return << ','
          << CsvField(variables) << '\n';
    }
    if (refinement) PrintRefinement(*refinement, r.episode);
    std::fflush(stdout);
  };
  std::vector<runtime::TrialEvent> events;
  if (auto s = RunTrainingWithFailover(*servers, spec, opts.seed, shown, seen, on_episode,
                                       dataset->get(), events);
      !s.ok()) {
    return Fail(s.message());
  }
  if (replay_differs) {
    return Fail(fmt::format(
        "the rerun after the lost server played episode {} unlike the first run: the servers "
        "do not simulate alike (another pong-server version?)",
        *replay_differs));
  }
  if (csv.is_open()) {
    csv.flush();
    if (!csv) return Fail("writing '" + opts.csv + "' failed");
  }
  if (!events.empty()) {
    fmt::print("events ({}):\n", events.size());
    for (const runtime::TrialEvent& e : events) PrintEvent(e);
  }
  if (!opts.events.empty()) {
    std::ofstream out(opts.events);
    for (const runtime::TrialEvent& e : events) out << EventJson(e).dump() << '\n';
    out.flush();
    if (!out) return Fail("writing '" + opts.events + "' failed");
  }
  return 0;
}

}  // namespace

void AddRandomCommand(CLI::App& app) {
  auto opts = std::make_shared<TrainOptions>();
  opts->agent = "random";
  opts->episodes = 5;
  auto* cmd = app.add_subcommand(
      "random", "Motor babbling: episodes of uniformly random actions (train --agent random)");
  cmd->add_option("--server", opts->servers,
                  "pong-server endpoint, e.g. tcp://127.0.0.1:5555 (none = embedded server)");
  AddCurveKeyFlags(*cmd, opts->key_files);
  AddServerWaitFlag(*cmd, opts->server_wait);
  AddFramesFlag(*cmd, opts->frames);
  cmd->add_option("--episodes", opts->episodes, "Episodes to play")
      ->capture_default_str()
      ->check(pong::client::WholeAtLeast(1));
  cmd->add_option("--seed", opts->seed, "Root seed (world and agent seeds derive from it)")
      ->capture_default_str()
      ->check(pong::client::UnsignedWhole());
  cmd->add_option("--csv", opts->csv, "Also write episode,hits,steps,return,variables here");
  AddDatasetFlags(*cmd, opts->dataset);
  cmd->callback([opts] { throw CLI::RuntimeError(RunTrain(*opts)); });
}

void AddTrainCommand(CLI::App& app) {
  auto opts = std::make_shared<TrainOptions>();
  auto* cmd = app.add_subcommand(
      "train", "One trial: perception's learning period, then episodes of one agent");
  cmd->add_option("--server", opts->servers,
                  "pong-server endpoint, e.g. tcp://127.0.0.1:5555 (none = embedded server)");
  AddCurveKeyFlags(*cmd, opts->key_files);
  AddServerWaitFlag(*cmd, opts->server_wait);
  AddFramesFlag(*cmd, opts->frames);
  cmd->add_option("--agent", opts->agent,
                  "random|full|loi|loo|qual-derived|tile-derived|tile-surface|single|landmarks|"
                  "iterating|scratch (docs/agent.md section 11; iterating and scratch bootstrap "
                  "again when they notice a change, see --change)")
      ->capture_default_str();
  std::vector<std::string> changes;
  for (const experiment::WorldChange& change : experiment::WorldChanges()) {
    changes.push_back(change.name);
  }
  cmd->add_option("--change", opts->change,
                  "Change the world at --change-episode, as experiment iteration does: "
                  "second-puck, obstacle or paddles-50 (the agent is not told)")
      ->check(CLI::IsMember(changes));
  cmd->add_option("--change-episode", opts->change_episode,
                  "--change: the learning episode from which the world is changed")
      ->capture_default_str()
      ->check(pong::client::WholeAtLeast(1));
  cmd->add_option("--variable", opts->variable,
                  "--agent single: the qualitative variable to learn over, e.g. \"y_l - y_p\"");
  cmd->add_option("--episodes", opts->episodes, "Learning episodes")
      ->capture_default_str()
      ->check(pong::client::WholeAtLeast(1));
  cmd->add_option("--seed", opts->seed, "Root seed (world and agent seeds derive from it)")
      ->capture_default_str()
      ->check(pong::client::UnsignedWhole());
  cmd->add_option("--eval-episodes", opts->evaluation_episodes,
                  "loi/loo: greedy evaluation episodes per variable at refinement")
      ->capture_default_str()
      ->check(pong::client::WholeAtLeast(1));
  cmd->add_option("--loo-baseline", opts->loo_baseline,
                  "loo: disable each variable from the set refined so far (refined) or from "
                  "the full set (full, the paper's text)")
      ->capture_default_str()
      ->check(CLI::IsMember({"refined", "full"}));
  cmd->add_flag("--eval-counts", opts->evaluation_counts,
                "loi/loo: the evaluation episodes take places among the trial's episodes "
                "(default: not counted, as in the paper's plots)");
  cmd->add_flag("--reset-weights", opts->reset_weights,
                "loi/loo: set every weight to 0 after refinement (default: keep them)");
  cmd->add_option("--redundancy-share", opts->redundancy_share,
                  "loi/loo: after refinement also drop a kept variable whose qualitative value "
                  "equals an earlier kept one's on at least this share of evaluation steps "
                  "(0 = off)")
      ->capture_default_str()
      ->check(pong::client::RealBetween(0.0, 1.0));
  cmd->add_option("--csv", opts->csv, "Also write episode,hits,steps,return,variables here");
  cmd->add_option("--events", opts->events,
                  "Also write the trial's events (iterating, scratch: noticed, bootstrapped, "
                  "refined, ...; landmarks: each landmark learned) here, one JSON object a line");
  cmd->add_option("--load-weights", opts->load_weights,
                  "Qualitative agents: start from the Sarsa weights in this file");
  cmd->add_option("--save-weights", opts->save_weights,
                  "Qualitative agents: save the learned Sarsa weights here at the end");
  cmd->add_option("--telemetry", opts->telemetry,
                  "Publish what the agent perceives each frame on this ZeroMQ PUB endpoint, "
                  "e.g. tcp://127.0.0.1:5560 (pong.telemetry.v1; pong-web --telemetry shows it)");
  AddDatasetFlags(*cmd, opts->dataset);
  cmd->callback([opts] { throw CLI::RuntimeError(RunTrain(*opts)); });
}

}  // namespace bootstrap::cli
