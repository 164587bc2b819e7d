// Networked tests of bootstrap::runtime: whole trials against the real pong-server binary
// (perception's learning period, then the agents' episodes, all through the client).

#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "agent/runtime/trial.h"
#include "client/client.h"
#include "tests/support/server_process.h"

namespace bootstrap::runtime {
namespace {

using pong::testing::ServerProcess;

class Trial : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    auto server = ServerProcess::Start();
    ASSERT_TRUE(server.ok()) << server.status().message();
    server_ = new ServerProcess(std::move(server).value());
  }
  static void TearDownTestSuite() {
    delete server_;
    server_ = nullptr;
  }

  static pong::client::Client Connect() {
    auto client = pong::client::Client::Connect(server_->endpoint());
    EXPECT_TRUE(client.ok()) << client.status().message();
    return std::move(client).value();
  }
  static std::vector<EpisodeRecord> Run(const TrialSpec& spec) {
    auto client = Connect();
    auto records = RunTrial(client, spec);
    EXPECT_TRUE(records.ok()) << records.status().message();
    return records.ok() ? std::move(records).value() : std::vector<EpisodeRecord>{};
  }

  static ServerProcess* server_;
};
ServerProcess* Trial::server_ = nullptr;

double MeanHits(const std::vector<EpisodeRecord>& records, int first, int last) {
  double sum = 0;
  for (int e = first; e <= last; ++e) sum += records[static_cast<size_t>(e - 1)].hits;
  return sum / (last - first + 1);
}

TEST_F(Trial, FullAgentHitsMoreInEpisodes21To30ThanIn1To10) {
  double early = 0, late = 0;
  constexpr int kSeeds = 3;
  for (uint64_t seed = 1; seed <= kSeeds; ++seed) {
    TrialSpec spec;
    spec.kind = AgentKind::kFull;
    spec.episodes = 30;
    spec.world_seed = 100 + seed;
    spec.agent_seed = 200 + seed;
    const auto records = Run(spec);
    ASSERT_EQ(records.size(), 30u);
    early += MeanHits(records, 1, 10) / kSeeds;
    late += MeanHits(records, 21, 30) / kSeeds;
  }
  RecordProperty("early_mean_hits", std::to_string(early));
  RecordProperty("late_mean_hits", std::to_string(late));
  EXPECT_GT(late, early) << "episodes 1-10: " << early << " hits, 21-30: " << late;
}

TEST_F(Trial, FullAgentUsesTheTenDerivedVariablesOfTableTwo) {
  TrialSpec spec;
  spec.episodes = 1;
  const auto records = Run(spec);
  ASSERT_EQ(records.size(), 1u);
  const std::vector<std::string> expected = {"d(y_l)",    "d(y_r)",    "d(x_p)",    "d(y_p)",
                                             "y_l - y_r", "y_l - x_p", "y_l - y_p", "y_r - x_p",
                                             "y_r - y_p", "x_p - y_p"};
  EXPECT_EQ(records[0].variables, expected);
}

TEST_F(Trial, TheSameSeedGivesTheSameRunBitForBit) {
  TrialSpec spec;
  spec.kind = AgentKind::kLeaveOneIn;
  spec.episodes = 8;
  spec.world_seed = 7;
  spec.agent_seed = 8;
  const auto a = Run(spec);
  const auto b = Run(spec);
  ASSERT_EQ(a.size(), 8u);
  ASSERT_EQ(b.size(), 8u);
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].hits, b[i].hits) << i;
    EXPECT_EQ(a[i].steps, b[i].steps) << i;
    EXPECT_EQ(a[i].episode_return, b[i].episode_return) << i;
    EXPECT_EQ(a[i].variables, b[i].variables) << i;
    EXPECT_EQ(a[i].refinement.has_value(), b[i].refinement.has_value()) << i;
  }
  spec.agent_seed = 9;
  const auto c = Run(spec);
  bool differs = false;
  for (size_t i = 0; i < c.size(); ++i) differs = differs || c[i].steps != a[i].steps;
  EXPECT_TRUE(differs) << "another agent seed should give another run";
}

TEST_F(Trial, EveryBaselineRunsAndReportsItsVariables) {
  struct Case {
    AgentKind kind;
    std::vector<std::string> variables;
  };
  const std::vector<Case> cases = {
      {AgentKind::kRandom, {}},
      {AgentKind::kQualDerived, {"y_l - y_p"}},
      {AgentKind::kTileDerived, {"y_l - y_p"}},
      {AgentKind::kTileSurface, {"y_p", "y_l"}},
  };
  for (const auto& c : cases) {
    TrialSpec spec;
    spec.kind = c.kind;
    spec.episodes = 2;
    int calls = 0;
    auto client = Connect();
    auto records = RunTrial(client, spec, [&](const EpisodeRecord&) { ++calls; });
    ASSERT_TRUE(records.ok()) << AgentKindName(c.kind) << ": " << records.status().message();
    ASSERT_EQ(records->size(), 2u);
    EXPECT_EQ(calls, 2);
    for (const auto& r : *records) {
      EXPECT_EQ(r.variables, c.variables) << AgentKindName(c.kind);
      EXPECT_GT(r.steps, 0);
      EXPECT_EQ(r.episode_return, r.hits - (r.reached_cap ? 0 : 1));
    }
  }
}

TEST_F(Trial, AnUnknownVariableIsAnErrorAndTheWorldIsClosed) {
  auto client = Connect();
  TrialSpec spec;
  spec.kind = AgentKind::kSingleVariable;
  spec.variable = "y_q - y_p";
  auto records = RunTrial(client, spec);
  ASSERT_FALSE(records.ok());
  EXPECT_EQ(records.status().code(), p2p::StatusCode::kNotFound);
  EXPECT_NE(records.status().message().find("y_l - y_p"), std::string::npos);
  auto worlds = client.ListWorlds();
  ASSERT_TRUE(worlds.ok());
  EXPECT_EQ(worlds->worlds_size(), 0);
}

TEST(AgentKind, NamesRoundTrip) {
  for (const char* name :
       {"random", "full", "loi", "loo", "qual-derived", "tile-derived", "tile-surface"}) {
    auto kind = ParseAgentKind(name);
    ASSERT_TRUE(kind.ok()) << name;
    EXPECT_EQ(AgentKindName(*kind), name);
  }
  EXPECT_FALSE(ParseAgentKind("sarsa").ok());
}

}  // namespace
}  // namespace bootstrap::runtime
