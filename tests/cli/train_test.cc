// bootstrap-agent train with the agents beyond the paper: iterating (a world changed with
// --change, what the agent noticed and did printed and written with --events), landmarks, and
// truth refused (it reads ground truth).

#include <filesystem>
#include <fstream>
#include <set>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/support/temp_path.h"
#include "tests/support/tool_run.h"

namespace {

using pong::testing::RunTool;

std::string Train(const std::string& args) {
  return std::string(BOOTSTRAP_AGENT_BINARY) + " train --episodes 3 --seed 1 " + args + " 2>&1";
}

TEST(Train, TheIteratingAgentPrintsAndWritesWhatItNoticedAndDid) {
  const auto events = pong::testing::UniqueTempPath("train_events.jsonl");
  std::filesystem::remove(events);
  // The paddles grow from episode 2: the agent notices it then and bootstraps again after it.
  const auto run = RunTool(Train(
      "--agent iterating --change paddles-50 --change-episode 2 --events " + events.string()));
  ASSERT_EQ(run.exit_status, 0) << run.output;
  EXPECT_NE(run.output.find("iterating agent on"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("episode 2: world-changed: "), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("episode 2, step 19: noticed: new-object: "), std::string::npos)
      << run.output;
  EXPECT_NE(run.output.find("after episode 2: bootstrapped: bootstrap 1: "), std::string::npos)
      << run.output;

  std::ifstream in(events);
  std::set<std::string> kinds;
  for (std::string line; std::getline(in, line);) {
    const auto e = nlohmann::json::parse(line);
    kinds.insert(e.at("kind").get<std::string>());
    if (e.at("kind") == "bootstrapped") {
      EXPECT_EQ(e.at("episode"), 2);
      EXPECT_EQ(e.at("kept").size(), 10u);  // every derived variable persists, with its weights
    }
  }
  EXPECT_EQ(kinds, (std::set<std::string>{"world-changed", "noticed", "bootstrapped"}));
  in.close();
  std::filesystem::remove(events);
}

TEST(Train, TheLandmarksAgentRuns) {
  const auto run = RunTool(Train("--agent landmarks"));
  ASSERT_EQ(run.exit_status, 0) << run.output;
  EXPECT_NE(run.output.find("landmarks agent on"), std::string::npos) << run.output;
}

TEST(Train, TheTruthAgentIsRefusedWithTheReason) {
  const auto run = RunTool(Train("--agent truth"));
  EXPECT_NE(run.exit_status, 0);
  EXPECT_NE(run.output.find("--agent truth reads ground truth"), std::string::npos) << run.output;
}

TEST(Train, AnUnknownChangeIsRefused) {
  const auto run = RunTool(Train("--agent iterating --change comet"));
  EXPECT_NE(run.exit_status, 0);
  EXPECT_NE(run.output.find("--change"), std::string::npos) << run.output;
}

}  // namespace
