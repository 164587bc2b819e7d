// experiment iteration (docs/experiments.md): its arms and their changes in the manifest, and a
// small run of the real trials over an embedded server: until the change the iterating, one-shot
// and scratch agents play the same episodes; the events say when the world changed, when each
// agent noticed and what it kept and added; a sharded run merges to the whole run, events
// included, and a resumed run changes nothing.

#include <filesystem>
#include <map>
#include <set>
#include <string>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include "agent/analysis/trial_table.h"
#include "agent/experiment/experiment_runner.h"
#include "agent/experiment/iteration_summary.h"
#include "tests/experiment/experiment_test_support.h"
#include "tests/support/temp_path.h"

namespace bootstrap::experiment {
namespace {

namespace fs = std::filesystem;
using runtime::AgentKind;

TEST(Iteration, FourRolesPerChangeWithTheChangeInTheManifest) {
  const ExperimentConfig config = DefaultConfig(ExperimentKind::kIteration);
  EXPECT_EQ(config.trials, 50);
  EXPECT_EQ(config.episodes, 40);
  ASSERT_EQ(config.arms.size(), 12u);
  std::set<std::string> settings;
  for (const Arm& arm : config.arms) {
    ASSERT_TRUE(arm.change.has_value()) << arm.name;
    EXPECT_EQ(arm.change->episode(), 15u);
    EXPECT_EQ(arm.name.substr(arm.name.find('/') + 1), arm.setting);
    settings.insert(arm.setting);
    const std::string role = arm.name.substr(0, arm.name.find('/'));
    EXPECT_EQ(arm.kind, role == "iterating" ? AgentKind::kIterating
                        : role == "scratch" ? AgentKind::kScratch
                        : role == "truth"   ? AgentKind::kTruth
                                            : AgentKind::kLeaveOneIn)
        << arm.name;
  }
  EXPECT_EQ(settings, (std::set<std::string>{"second-puck", "obstacle", "paddles-50"}));
  const nlohmann::json manifest = ManifestJson(config);
  EXPECT_EQ(manifest["agents"][4]["change"]["kind"], "obstacle");
  EXPECT_EQ(manifest["agents"][4]["change"]["height"], 40);
  auto back = ConfigFromManifest(manifest);
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_EQ(back->arms, config.arms);
  EXPECT_EQ(ManifestJson(*back), manifest);
  EXPECT_EQ(MakeTrialSpec(config, config.arms[8], 0).change->paddle_height(), 50u);
  EXPECT_TRUE(MakeTrialSpec(config, config.arms[3], 0).reference_perception);
  EXPECT_FALSE(MakeTrialSpec(config, config.arms[0], 0).reference_perception);

  ExperimentConfig short_run = config;
  short_run.episodes = 10;
  const p2p::Status s = short_run.Validate();
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("--episodes 15"), std::string::npos) << s.message();
}

TEST(IterationEndToEnd, SameEpisodesUntilTheChangeThenEventsShardsAndResume) {
  // The truth arms read the worlds' true state.
  auto pool = cli::ServerPool::Open({}, {}, 5000, pong::server::EmbeddedTransport::kInProcess,
                                    /*truth_served=*/true);
  ASSERT_TRUE(pool.ok()) << pool.status().message();
  const fs::path root = pong::testing::UniqueTempPath("iteration_experiment");
  fs::remove_all(root);
  ExperimentConfig config = DefaultConfig(ExperimentKind::kIteration);
  config.trials = 2;
  config.episodes = 17;
  auto report = RunExperiment(config, root / "whole", InterleavedWorkers(*pool, 6), Quiet(2));
  ASSERT_TRUE(report.ok()) << report.status().message();

  auto rows = analysis::ParseCsv(Slurp(root / "whole" / "trials.csv"));
  ASSERT_TRUE(rows.ok()) << rows.status().message();
  // (agent, trial) -> episodes
  std::map<std::pair<std::string, int>, std::vector<EpisodeRecord>> runs;
  for (const auto& r : *rows) runs[{r.agent, r.trial}].push_back(r.record);
  for (const Arm& arm : config.arms) {
    if (arm.kind == AgentKind::kTruth) continue;  // no learning period: other episodes
    for (int trial = 0; trial < config.trials; ++trial) {
      const auto& mine = runs[{arm.name, trial}];
      const auto& loi = runs[{"one-shot/second-puck", trial}];
      ASSERT_EQ(mine.size(), 17u);
      for (int e = 0; e < 14; ++e) {
        EXPECT_EQ(mine[e].hits, loi[e].hits) << arm.name << " trial " << trial << " ep " << e + 1;
        EXPECT_EQ(mine[e].steps, loi[e].steps) << arm.name << " trial " << trial;
      }
    }
  }

  // Every iterating and scratch trial: the world changed at 15, noticed after it, within 40
  // frames, and bootstrapped again; the second puck adds its 11 derived variables.
  nlohmann::json events = nlohmann::json::array();
  std::istringstream lines(Slurp(root / "whole" / "events.jsonl"));
  for (std::string line; std::getline(lines, line);) events.push_back(nlohmann::json::parse(line));
  std::map<std::pair<std::string, int>, std::vector<nlohmann::json>> of;
  for (const auto& e : events) of[{e["agent"], e["trial"]}].push_back(e);
  for (const Arm& arm : config.arms) {
    if (arm.kind == AgentKind::kLeaveOneIn) continue;
    if (arm.kind == AgentKind::kTruth) {
      // The reference notices the second puck at once, on its first frame, and adds its
      // variables; its variables do not change with the obstacle or the paddles' height.
      for (int trial = 0; trial < config.trials; ++trial) {
        int bootstraps = 0;
        for (const auto& e : of[{arm.name, trial}]) {
          if (e["kind"] == "noticed") {
            EXPECT_EQ(e["frames_since_change"], 0) << e.dump();
          }
          if (e["kind"] == "bootstrapped") {
            ++bootstraps;
            EXPECT_EQ(e["added"].size(), 11u) << e.dump();
          }
        }
        EXPECT_EQ(bootstraps, arm.setting == "second-puck" ? 1 : 0) << arm.name;
      }
      continue;
    }
    for (int trial = 0; trial < config.trials; ++trial) {
      bool changed = false, noticed = false, bootstrapped = false;
      for (const auto& e : of[{arm.name, trial}]) {
        if (e["kind"] == "world-changed") {
          changed = true;
          EXPECT_EQ(e["episode"], 15);
        }
        if (e["kind"] == "noticed" && changed && !noticed) {
          noticed = true;
          EXPECT_EQ(e["episode"], 15) << e.dump();
          EXPECT_GE(e["frames_since_change"].get<int>(), 0);
          EXPECT_LE(e["frames_since_change"].get<int>(), 40);
        }
        if (e["kind"] == "bootstrapped" && noticed && !bootstrapped) {
          bootstrapped = true;
          if (arm.setting == "second-puck") {
            EXPECT_EQ(e["kept"].size(), 10u) << e.dump();
            EXPECT_EQ(e["added"].size(), 11u) << e.dump();
          } else {
            EXPECT_EQ(e["kept"].size(), 10u) << e.dump();
            EXPECT_TRUE(e["added"].empty()) << e.dump();
          }
          // What refinement kept before the change is kept (iterating); scratch starts over.
          const bool from_kept = e["what"].get<std::string>().find(
                                     "from the kept set y_l - y_p, y_r - y_p") != std::string::npos;
          EXPECT_EQ(from_kept, arm.kind == AgentKind::kIterating) << e.dump();
        }
        // The taller paddles and the obstacle leave the kept set good: the refinement after
        // the change confirms it alone and evaluates nothing else.
        if (e["kind"] == "refined" && bootstrapped && arm.kind == AgentKind::kIterating &&
            arm.setting != "second-puck") {
          EXPECT_EQ(e["kept"], nlohmann::json({"y_l - y_p", "y_r - y_p"})) << e.dump();
          EXPECT_NE(e["what"].get<std::string>().find("kept as it is"), std::string::npos)
              << e.dump();
        }
      }
      EXPECT_TRUE(changed && noticed && bootstrapped) << arm.name << " trial " << trial;
    }
  }
  const nlohmann::json iteration = IterationRows(config, *rows, events);
  ASSERT_EQ(iteration.size(), 3u);
  EXPECT_EQ(iteration[0]["iterating"]["frames_until_noticed"]["n"], 2);
  EXPECT_EQ(iteration[0]["one-shot"]["frames_until_noticed"]["n"], 0);

  // Two shards merge to the whole run, events included; resuming changes nothing.
  std::vector<fs::path> shards;
  for (int i = 0; i < 2; ++i) {
    ExperimentConfig part = config;
    part.shard = {i, 2};
    shards.push_back(root / fmt::format("shard{}", i));
    ASSERT_TRUE(RunExperiment(part, shards.back(), InterleavedWorkers(*pool, 6), Quiet(2)).ok());
  }
  ASSERT_TRUE(MergeShards(shards, root / "merged", Quiet(2)).ok());
  for (const char* file : {"trials.csv", "summary.json", "events.jsonl"}) {
    EXPECT_EQ(Slurp(root / "merged" / file), Slurp(root / "whole" / file)) << file;
  }
  const std::string before = Slurp(root / "whole" / "events.jsonl");
  auto again = RunExperiment(config, root / "whole", InterleavedWorkers(*pool, 6), Quiet(2));
  ASSERT_TRUE(again.ok()) << again.status().message();
  EXPECT_EQ(again->units_run, 0);
  EXPECT_EQ(Slurp(root / "whole" / "events.jsonl"), before);
  fs::remove_all(root);
}

}  // namespace
}  // namespace bootstrap::experiment
