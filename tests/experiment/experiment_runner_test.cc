#include "agent/experiment/experiment_runner.h"

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <thread>

#include <gtest/gtest.h>

#include "agent/experiment/progress_bar.h"
#include "pong/common/rng.h"
#include "tests/experiment/experiment_test_support.h"
#include "tests/support/temp_path.h"

namespace bootstrap::experiment {
namespace {

namespace fs = std::filesystem;
using runtime::AgentKind;
using runtime::TrialResult;
using runtime::TrialSpec;
using WorkerResult = p2p::Result<std::unique_ptr<runtime::TrialWorker>>;

// Variables from their text, as the command line reads them.
std::vector<learning::Variable> Variables(const std::vector<std::string>& texts) {
  std::vector<learning::Variable> variables;
  variables.reserve(texts.size());
  for (const auto& t : texts) variables.push_back(*learning::ParseVariable(t));
  return variables;
}

// A deterministic stand-in for runtime::RunTrial: a pure function of the spec. Agents differ
// in skill (random < full < loo < loi) so the paper's comparisons have a known answer, and
// hits grow with the episode like a learning curve.
p2p::Result<TrialResult> FakeTrial(const TrialSpec& spec,
                                   const runtime::EpisodeCallback& on_episode) {
  int skill = 0;
  switch (spec.kind) {
    case AgentKind::kRandom:
      skill = 0;
      break;
    case AgentKind::kFull:
      skill = 4;
      break;
    case AgentKind::kLeaveOneOut:
      skill = 8;
      break;
    case AgentKind::kLeaveOneIn:
      skill = 12;
      break;
    default:
      skill = 2;
  }
  p2p::Rng rng(spec.world_seed ^ (spec.agent_seed * 3) ^ static_cast<uint64_t>(skill));
  TrialResult result;
  for (int e = 1; e <= spec.episodes; ++e) {
    EpisodeRecord r;
    r.episode = e;
    r.hits = skill * e / spec.episodes + static_cast<int>(rng.UniformInt(4));
    r.reached_cap = r.hits >= 14;
    r.steps = r.reached_cap ? 1000 : 40 * (r.hits + 1);
    r.episode_return = r.hits - (r.reached_cap ? 0 : 1);
    r.variables = {"d(y_p)", "y_l - y_p"};
    if (on_episode) on_episode(r, nullptr);
    result.episodes.push_back(r);
  }
  return result;
}

WorkerFactory FakeWorkers() {
  return [](int) -> WorkerResult { return runtime::MakeSequentialWorker(FakeTrial); };
}

ExperimentConfig SmallFig5(int trials = 6, int episodes = 12) {
  ExperimentConfig config = DefaultConfig(ExperimentKind::kFig5);
  config.trials = trials;
  config.episodes = episodes;
  config.seed = 2008;
  config.world_config = {{"width", 300}, {"height", 200}, {"max_steps", 1000}};
  return config;
}

class Runner : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = pong::testing::UniqueTempPath("experiment_test");
    fs::remove_all(root_);
    fs::create_directories(root_);
  }
  void TearDown() override {
    if (std::getenv("EXPERIMENT_TEST_KEEP") == nullptr) fs::remove_all(root_);
  }

  fs::path Dir(const std::string& name) const { return root_ / name; }

  // The uninterrupted reference run.
  void RunReference(const ExperimentConfig& config, const fs::path& dir) {
    auto report = RunExperiment(config, dir, FakeWorkers(), Quiet());
    ASSERT_TRUE(report.ok()) << report.status().message();
  }

  void ExpectSameResults(const fs::path& a, const fs::path& b) {
    EXPECT_EQ(Slurp(a / "summary.json"), Slurp(b / "summary.json"));
    EXPECT_EQ(Slurp(a / "trials.csv"), Slurp(b / "trials.csv"));
    EXPECT_FALSE(Slurp(a / "summary.json").empty());
  }

  fs::path root_;
};

TEST_F(Runner, SummaryHasThePaperFields) {
  const ExperimentConfig config = SmallFig5();
  auto report = RunExperiment(config, Dir("run"), FakeWorkers(), Quiet());
  ASSERT_TRUE(report.ok()) << report.status().message();
  EXPECT_EQ(report->units_total, 6 * 4);
  EXPECT_EQ(report->units_run, 24);
  EXPECT_EQ(report->steps, [&] {
    int64_t steps = 0;
    for (int k = 0; k < config.trials; ++k) {
      for (const Arm& arm : config.arms) {
        const auto result = FakeTrial(MakeTrialSpec(config, arm, k), {});
        for (const auto& r : result->episodes) steps += r.steps;
      }
    }
    return steps;
  }());

  const auto summary = nlohmann::json::parse(Slurp(Dir("run") / "summary.json"));
  EXPECT_EQ(summary, report->summary);
  EXPECT_EQ(summary["experiment"], "fig5");
  EXPECT_EQ(summary["trials"], 6);
  EXPECT_EQ(summary["episodes"], 12);
  EXPECT_EQ(summary["seed"], 2008);
  EXPECT_EQ(summary["world_config"]["width"], 300);
  EXPECT_EQ(summary["agent_order"], nlohmann::json({"random", "full", "loi", "loo"}));

  // Recompute the full agent's episode-12 mean and cap count from the fake directly.
  double sum = 0;
  int reaching_cap = 0;
  for (int k = 0; k < config.trials; ++k) {
    const auto records = FakeTrial(MakeTrialSpec(config, config.arms[1], k), {})->episodes;
    sum += records.back().hits;
    reaching_cap += std::any_of(records.begin(), records.end(),
                                [](const EpisodeRecord& r) { return r.reached_cap; });
  }
  const auto& full = summary["agents"]["full"];
  ASSERT_EQ(full["mean_hits"].size(), 12u);
  ASSERT_EQ(full["ci95_low"].size(), 12u);
  ASSERT_EQ(full["ci95_high"].size(), 12u);
  EXPECT_DOUBLE_EQ(full["mean_hits"][11].get<double>(), sum / config.trials);
  EXPECT_LE(full["ci95_low"][11].get<double>(), full["mean_hits"][11].get<double>());
  EXPECT_GE(full["ci95_high"][11].get<double>(), full["mean_hits"][11].get<double>());
  EXPECT_EQ(full["trials_reaching_cap"], reaching_cap);
  EXPECT_EQ(summary["agents"]["random"]["trials_reaching_cap"], 0);
  EXPECT_DOUBLE_EQ(full["mean_variables_last_episode"].get<double>(), 2.0);

  // The six fig5 claims over the last 10 episodes, then over all episodes; the fake's skills
  // order the agents random < full < loo < loi, so every claim holds.
  const auto& comparisons = summary["comparisons"];
  ASSERT_EQ(comparisons.size(), 12u);
  for (size_t i = 0; i < comparisons.size(); ++i) {
    const auto& c = comparisons[i];
    EXPECT_EQ(c["episodes"], i < 6 ? nlohmann::json({3, 12}) : nlohmann::json({1, 12}));
    EXPECT_GT(c["mean_better"].get<double>(), c["mean_worse"].get<double>()) << c["claim"];
    EXPECT_TRUE(c["significant"].get<bool>()) << c["claim"];
    EXPECT_LT(c["p_one_sided"].get<double>(), 0.05);
    EXPECT_LT(c["p_one_sided"].get<double>(), c["p_two_sided"].get<double>());
    ASSERT_TRUE(c["paired"].is_object()) << c["claim"];
    EXPECT_EQ(c["paired"]["df"], 5);
    EXPECT_TRUE(c["paired"]["significant"].get<bool>()) << c["claim"];
  }
  EXPECT_EQ(comparisons[0]["claim"], "full > random (episodes 3-12)");
  EXPECT_EQ(comparisons[11]["claim"], "loi > loo (episodes 1-12)");
}

TEST_F(Runner, ResultDoesNotDependOnJobs) {
  const ExperimentConfig config = SmallFig5(9, 5);
  RunReference(config, Dir("one"));
  auto report = RunExperiment(config, Dir("three"), FakeWorkers(), Quiet(3));
  ASSERT_TRUE(report.ok()) << report.status().message();
  ExpectSameResults(Dir("one"), Dir("three"));
}

TEST_F(Runner, FailedRunResumesToTheSameResult) {
  const ExperimentConfig config = SmallFig5();
  RunReference(config, Dir("reference"));

  // A server that goes away after 10 trials.
  std::atomic<int> calls{0};
  const WorkerFactory flaky = [&](int) -> WorkerResult {
    return runtime::MakeSequentialWorker(
        [&](const TrialSpec& spec, const runtime::EpisodeCallback& cb) -> p2p::Result<TrialResult> {
          if (calls++ >= 10) return p2p::Unavailable("server unavailable at tcp://x");
          return FakeTrial(spec, cb);
        });
  };
  auto failed = RunExperiment(config, Dir("resumed"), flaky, Quiet(2));
  ASSERT_FALSE(failed.ok());
  EXPECT_EQ(failed.status().code(), p2p::StatusCode::kUnavailable);
  EXPECT_NE(failed.status().message().find("server unavailable"), std::string::npos);
  EXPECT_NE(failed.status().message().find("resume"), std::string::npos);
  EXPECT_FALSE(fs::exists(Dir("resumed") / "summary.json"));
  // A torn temporary file, as a kill during a write leaves, is ignored and removed.
  std::ofstream(Dir("resumed") / "units" / "trial-000005-agent-01.csv.tmp") << "\"full\",5,";

  auto resumed = RunExperiment(config, Dir("resumed"), FakeWorkers(), Quiet(2));
  ASSERT_TRUE(resumed.ok()) << resumed.status().message();
  EXPECT_EQ(resumed->units_skipped, 10);
  EXPECT_EQ(resumed->units_run, 24 - 10);
  EXPECT_FALSE(fs::exists(Dir("resumed") / "units" / "trial-000005-agent-01.csv.tmp"));
  ExpectSameResults(Dir("reference"), Dir("resumed"));

  // Running a finished experiment again runs nothing and changes nothing.
  auto again = RunExperiment(config, Dir("resumed"), FakeWorkers(), Quiet());
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again->units_run, 0);
  ExpectSameResults(Dir("reference"), Dir("resumed"));
}

TEST_F(Runner, KilledRunResumesToTheSameResult) {
  const ExperimentConfig config = SmallFig5(8, 6);
  RunReference(config, Dir("reference"));

  const fs::path dir = Dir("killed");
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    // Six trials finish, then every worker hangs inside a trial until it is killed, so the
    // kill always lands mid-run, however loaded the machine.
    std::atomic<int> calls{0};
    const WorkerFactory hang = [&calls](int) -> WorkerResult {
      return runtime::MakeSequentialWorker(
          [&calls](const TrialSpec& spec, const runtime::EpisodeCallback& cb) {
            if (calls++ >= 6) std::this_thread::sleep_for(std::chrono::minutes(5));
            return FakeTrial(spec, cb);
          });
    };
    auto r = RunExperiment(config, dir, hang, Quiet(2));
    ::_exit(r.ok() ? 0 : 1);
  }
  // Kill (SIGKILL: no cleanup) once some, but not all, units are on disk.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  size_t done = 0;
  while (std::chrono::steady_clock::now() < deadline) {
    std::error_code ec;
    done = 0;
    for (const auto& e : fs::directory_iterator(dir / "units", ec)) {
      done += e.path().extension() == ".csv";
    }
    if (done >= 6) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  ::kill(child, SIGKILL);
  int status = 0;
  ::waitpid(child, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status));
  ASSERT_EQ(done, 6u);

  auto resumed = RunExperiment(config, dir, FakeWorkers(), Quiet(2));
  ASSERT_TRUE(resumed.ok()) << resumed.status().message();
  EXPECT_EQ(resumed->units_skipped, 6);
  EXPECT_EQ(resumed->units_run, 32 - 6);
  ExpectSameResults(Dir("reference"), dir);
}

TEST_F(Runner, RestartWithOtherArgsIsRefused) {
  ExperimentConfig config = SmallFig5(4, 3);
  RunReference(config, Dir("run"));
  config.trials = 5;
  config.seed = 7;
  auto r = RunExperiment(config, Dir("run"), FakeWorkers(), Quiet());
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), p2p::StatusCode::kFailedPrecondition);
  EXPECT_NE(r.status().message().find("trials: 5 now, 4 in the directory"), std::string::npos)
      << r.status().message();
  EXPECT_NE(r.status().message().find("seed: 7 now"), std::string::npos);
}

TEST_F(Runner, CorruptUnitIsReported) {
  const ExperimentConfig config = SmallFig5(3, 4);
  RunReference(config, Dir("run"));
  const fs::path unit = Dir("run") / "units" / "trial-000001-agent-02.csv";
  ASSERT_TRUE(fs::exists(unit));
  std::string text = Slurp(unit);
  text.replace(text.find("\"loi\",1,2,"), 10, "\"loi\",1,9,");
  std::ofstream(unit, std::ios::trunc) << text;
  auto r = RunExperiment(config, Dir("run"), FakeWorkers(), Quiet());
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), p2p::StatusCode::kDataLoss);
  EXPECT_NE(r.status().message().find("trial 1 of agent 'loi'"), std::string::npos)
      << r.status().message();
}

TEST_F(Runner, MergedShardsEqualOneRun) {
  const ExperimentConfig config = SmallFig5(7, 5);
  RunReference(config, Dir("whole"));
  std::vector<fs::path> shards;
  for (int i = 0; i < 3; ++i) {
    ExperimentConfig part = config;
    part.shard = {i, 3};
    shards.push_back(Dir("shard" + std::to_string(i)));
    auto r = RunExperiment(part, shards.back(), FakeWorkers(), Quiet(2));
    ASSERT_TRUE(r.ok()) << r.status().message();
    EXPECT_EQ(r->summary["shard"], part.shard.ToString());
  }
  // The shards in any order.
  auto merged = MergeShards({shards[2], shards[0], shards[1]}, Dir("merged"), Quiet());
  ASSERT_TRUE(merged.ok()) << merged.status().message();
  ExpectSameResults(Dir("whole"), Dir("merged"));
  EXPECT_EQ(Slurp(Dir("whole") / "experiment.json"), Slurp(Dir("merged") / "experiment.json"));

  auto missing = MergeShards({shards[0], shards[2]}, Dir("merged2"), Quiet());
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.status().message().find("shard 1/3 is missing"), std::string::npos)
      << missing.status().message();
  auto twice = MergeShards({shards[0], shards[0], shards[1]}, Dir("merged3"), Quiet());
  ASSERT_FALSE(twice.ok());
  EXPECT_NE(twice.status().message().find("given twice"), std::string::npos);
}

TEST_F(Runner, MergeRefusesOtherExperiments) {
  ExperimentConfig a = SmallFig5(4, 3);
  a.shard = {0, 2};
  ExperimentConfig b = a;
  b.shard = {1, 2};
  b.seed = 99;
  ASSERT_TRUE(RunExperiment(a, Dir("a"), FakeWorkers(), Quiet()).ok());
  ASSERT_TRUE(RunExperiment(b, Dir("b"), FakeWorkers(), Quiet()).ok());
  auto r = MergeShards({Dir("a"), Dir("b")}, Dir("m"), Quiet());
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("other arguments"), std::string::npos);
}

TEST_F(Runner, TrialErrorsNameTheTrial) {
  const ExperimentConfig config = SmallFig5(2, 2);
  const WorkerFactory bad = [](int) -> WorkerResult {
    return runtime::MakeSequentialWorker(
        [](const TrialSpec& spec, const runtime::EpisodeCallback& cb) -> p2p::Result<TrialResult> {
          if (spec.kind == AgentKind::kLeaveOneOut) return p2p::InvalidArgument("no such variable");
          return FakeTrial(spec, cb);
        });
  };
  auto r = RunExperiment(config, Dir("run"), bad, Quiet());
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("trial 0 of agent 'loo': no such variable"),
            std::string::npos)
      << r.status().message();
}

TEST_F(Runner, MisnumberedEpisodesAreRefused) {
  const ExperimentConfig config = SmallFig5(2, 3);
  const WorkerFactory shuffled = [](int) -> WorkerResult {
    return runtime::MakeSequentialWorker(
        [](const TrialSpec& spec, const runtime::EpisodeCallback& cb) -> p2p::Result<TrialResult> {
          auto result = FakeTrial(spec, cb);
          std::swap(result->episodes.front(), result->episodes.back());
          return result;
        });
  };
  auto r = RunExperiment(config, Dir("run"), shuffled, Quiet());
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), p2p::StatusCode::kInternal);
  EXPECT_NE(r.status().message().find("expected episodes 1 to 3 in order"), std::string::npos)
      << r.status().message();
  EXPECT_TRUE(fs::is_empty(Dir("run") / "units"));
}

TEST_F(Runner, Fig6LoiAgentsAreTheVariables) {
  ExperimentConfig config = DefaultConfig(
      ExperimentKind::kFig6Loi, Variables({"d(y_p)", "y_l - y_p", "y_r - y_p", "x_p - y_p"}));
  config.trials = 4;
  config.episodes = 3;
  std::vector<std::string> seen;
  std::mutex mu;
  const WorkerFactory record = [&](int) -> WorkerResult {
    return runtime::MakeSequentialWorker(
        [&](const TrialSpec& spec, const runtime::EpisodeCallback& cb) {
          EXPECT_EQ(spec.kind, AgentKind::kSingleVariable);
          std::lock_guard lock(mu);
          seen.push_back(spec.variable ? spec.variable->Name() : "");
          return FakeTrial(spec, cb);
        });
  };
  auto r = RunExperiment(config, Dir("run"), record, Quiet());
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_TRUE(r->summary["agents"].contains("y_l - y_p"));
  EXPECT_EQ(seen.size(), 16u);
  // y_r - y_p and y_l - y_p are each compared with the two other variables.
  EXPECT_EQ(r->summary["comparisons"].size(), 4u);
  EXPECT_EQ(r->summary["comparisons"][0]["claim"], "y_r - y_p > d(y_p) (episodes 1-3)");
}

TEST_F(Runner, PlotsArePngsDrawnByGnuplot) {
  if (!fs::exists("/usr/bin/gnuplot")) GTEST_SKIP() << "gnuplot is not installed";
  RunOptions options = Quiet();
  options.plots = true;
  struct Case {
    ExperimentConfig config;
    std::vector<std::string> pngs;
  };
  ExperimentConfig loi =
      DefaultConfig(ExperimentKind::kFig6Loi, Variables({"y_l - y_p", "d(x_p)"}));
  ExperimentConfig tiles = DefaultConfig(ExperimentKind::kFig6Tiles);
  for (auto* c : {&loi, &tiles}) {
    c->trials = 3;
    c->episodes = 4;
  }
  const std::vector<Case> cases = {{SmallFig5(), {"fig5.png"}},
                                   {loi, {"fig6_loi.png", "fig6_loi_curves.png"}},
                                   {tiles, {"fig6_tiles.png"}}};
  for (const Case& c : cases) {
    const fs::path dir = Dir(ExperimentKindName(c.config.kind));
    auto r = RunExperiment(c.config, dir, FakeWorkers(), options);
    ASSERT_TRUE(r.ok()) << r.status().message();
    ASSERT_EQ(r->plots.size(), c.pngs.size());
    for (const auto& png : c.pngs) {
      const std::string bytes = Slurp(dir / png);
      ASSERT_GT(bytes.size(), 1000u) << png;
      EXPECT_EQ(bytes.substr(0, 8), "\x89PNG\r\n\x1a\n") << png;
      EXPECT_TRUE(fs::exists(dir / "plots" / (fs::path(png).stem().string() + ".gp")));
    }
  }
}

TEST(ProgressBar, LineShowsTrialsRateAndTimeLeft) {
  EXPECT_EQ(ProgressBar::FormatLine(400, 800, 200, 6'000'000, 100.0),
            "[##########----------] 400/800 trials  60.0k steps/s  elapsed 1m40s  left 3m20s");
  EXPECT_EQ(ProgressBar::FormatLine(0, 8, 0, 0, 0.0),
            "[--------------------] 0/8 trials  0 steps/s  elapsed 0s  left ?");
}

TEST(ExperimentConfig, SeedsAreTheDocumentedDerivation) {
  ExperimentConfig config = SmallFig5();
  const TrialSpec spec = MakeTrialSpec(config, config.arms[2], 17);
  EXPECT_EQ(spec.world_seed, p2p::DeriveSeed(2008, "world", 17));
  EXPECT_EQ(spec.agent_seed, p2p::DeriveSeed(2008, "agent", 17));
  EXPECT_NE(spec.world_seed, spec.agent_seed);
  EXPECT_EQ(spec.kind, AgentKind::kLeaveOneIn);
  EXPECT_EQ(spec.episodes, 12);
}

TEST(ExperimentConfig, DefaultsAreThePapers) {
  const auto fig5 = DefaultConfig(ExperimentKind::kFig5);
  EXPECT_EQ(fig5.trials, 200);
  EXPECT_EQ(fig5.episodes, 30);
  EXPECT_EQ(fig5.arms.size(), 4u);
  EXPECT_EQ(DefaultEpisodes(ExperimentKind::kFig6Loi), 40);
  const auto tiles = DefaultConfig(ExperimentKind::kFig6Tiles);
  EXPECT_EQ(tiles.trials, 50);
  EXPECT_EQ(tiles.episodes, 10);
}

TEST(ExperimentConfig, ShardAndKindParsing) {
  auto s = ParseShard("1/3");
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(s->index, 1);
  EXPECT_EQ(s->count, 3);
  EXPECT_TRUE(s->Owns(4));
  EXPECT_FALSE(s->Owns(3));
  EXPECT_FALSE(ParseShard("3/3").ok());
  EXPECT_FALSE(ParseShard("1").ok());
  EXPECT_FALSE(ParseShard("a/2").ok());
  EXPECT_TRUE(ParseExperimentKind("fig6-tiles").ok());
  EXPECT_FALSE(ParseExperimentKind("fig7").ok());
}

TEST(ExperimentConfig, AShardOwnsAsManyTrialsAsItsOwnsRuleSelects) {
  for (int count = 1; count <= 5; ++count) {
    for (int index = 0; index < count; ++index) {
      const Shard shard{index, count};
      for (int trials = 0; trials <= 12; ++trials) {
        int owned = 0;
        for (int k = 0; k < trials; ++k) owned += shard.Owns(k) ? 1 : 0;
        EXPECT_EQ(shard.OwnedTrials(trials), owned) << shard.ToString() << " of " << trials;
      }
    }
  }
}

TEST(ExperimentConfig, ManifestRoundTrips) {
  ExperimentConfig config =
      DefaultConfig(ExperimentKind::kFig6Loi, Variables({"y_l - y_p", "d(x_p)"}));
  config.world_overrides.pixel_noise = 0.01;
  config.world_overrides.max_steps = 500;
  const auto manifest = ManifestJson(config);
  auto back = ConfigFromManifest(manifest);
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_EQ(back->arms, config.arms);
  EXPECT_EQ(back->world_overrides, config.world_overrides);
  EXPECT_EQ(ManifestJson(*back), manifest);
}

}  // namespace
}  // namespace bootstrap::experiment
