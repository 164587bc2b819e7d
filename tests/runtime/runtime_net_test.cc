// Networked tests of bootstrap::runtime: whole trials against the real pong-server binary
// (perception's learning period, then the agents' episodes, all through the client).

#include <algorithm>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "agent/learning/sarsa_lambda.h"
#include "agent/runtime/trial.h"
#include "pong/client/client.h"
#include "pong/common/rng.h"
#include "tests/support/temp_path.h"
#include "tests/support/test_client.h"

namespace bootstrap::runtime {
namespace {

class Trial : public pong::testing::SharedServerTest {
 protected:
  static TrialResult Run(const TrialSpec& spec, const EpisodeCallback& on_episode = {}) {
    auto client = Connect();
    auto result = RunTrial(client, spec, on_episode);
    EXPECT_TRUE(result.ok()) << result.status().message();
    return result.ok() ? std::move(result).value() : TrialResult{};
  }
};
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
    const auto records = Run(spec).episodes;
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
  const auto records = Run(spec).episodes;
  ASSERT_EQ(records.size(), 1u);
  const std::vector<std::string> expected = {"d(y_l)",    "d(y_r)",    "d(x_p)",    "d(y_p)",
                                             "y_l - y_r", "y_l - x_p", "y_l - y_p", "y_r - x_p",
                                             "y_r - y_p", "x_p - y_p"};
  EXPECT_EQ(records[0].variables, expected);
}

// `bootstrap-agent train --agent loi --seed 2`: reaches 5 hits in episode 8 and refines.
TrialSpec RefiningSpec() {
  TrialSpec spec;
  spec.kind = AgentKind::kLeaveOneIn;
  spec.episodes = 10;
  spec.world_seed = p2p::DeriveSeed(2, "world");
  spec.agent_seed = p2p::DeriveSeed(2, "agent");
  return spec;
}

TEST_F(Trial, LeaveOneInRefinesOnceAtTheThreshold) {
  std::vector<int> reported;  // episodes whose callback got a refinement report
  const auto result = Run(
      RefiningSpec(), [&](const EpisodeRecord& r, const learning::RefinementReport* refinement) {
        if (refinement) reported.push_back(r.episode);
      });
  const auto& records = result.episodes;
  ASSERT_EQ(records.size(), 10u);
  ASSERT_TRUE(result.refinement.has_value());
  const int after = result.refinement->after_episode;
  EXPECT_EQ(reported, std::vector<int>{after});
  ASSERT_GE(after, 1);
  const size_t i = static_cast<size_t>(after - 1);
  ASSERT_LT(i, records.size());
  const int threshold = RefiningSpec().refinement.threshold_hits;
  for (size_t j = 0; j < i; ++j) EXPECT_LT(records[j].hits, threshold) << "episode " << j + 1;
  EXPECT_GE(records[i].hits, threshold);
  const auto& report = result.refinement->report;
  EXPECT_EQ(report.contributions.size(), 10u);
  EXPECT_EQ(report.evaluation_episodes, 10 * learning::RefinementConfig{}.evaluation_episodes);
  const auto& kept = report.kept;
  EXPECT_TRUE(std::find(kept.begin(), kept.end(), "y_l - y_p") != kept.end() ||
              std::find(kept.begin(), kept.end(), "y_r - y_p") != kept.end());
  EXPECT_LT(kept.size(), 10u);
  for (size_t j = i + 1; j < records.size(); ++j) EXPECT_EQ(records[j].variables, kept);
  for (size_t j = 0; j <= i; ++j) EXPECT_EQ(records[j].variables.size(), 10u);
}

TEST_F(Trial, TheSameSeedGivesTheSameRunBitForBit) {
  const TrialSpec spec = RefiningSpec();
  const auto a = Run(spec);
  const auto b = Run(spec);
  ASSERT_EQ(a.episodes.size(), 10u);
  ASSERT_TRUE(a.refinement.has_value());
  EXPECT_TRUE(a == b) << "the episodes or the refinement differ";
}

TEST_F(Trial, RowRunAndRowDeltaFramesGiveTheSameRunAsPackedFrames) {
  TrialSpec packed = RefiningSpec();
  packed.frames = pong::v1::FRAME_ENCODING_PACKED_BITS;
  const auto a = Run(packed);
  ASSERT_EQ(a.episodes.size(), 10u);
  ASSERT_TRUE(a.refinement.has_value());
  for (const auto encoding :
       {pong::v1::FRAME_ENCODING_ROW_RUNS, pong::v1::FRAME_ENCODING_ROW_DELTA}) {
    SCOPED_TRACE(pong::v1::FrameEncoding_Name(encoding));
    TrialSpec other = packed;
    other.frames = encoding;
    const auto b = Run(other);
    EXPECT_EQ(a.episodes, b.episodes);
    ASSERT_TRUE(b.refinement.has_value());
    EXPECT_EQ(a.refinement->report.kept, b.refinement->report.kept);
  }
}

TEST_F(Trial, AnEncodingTheServerDoesNotKnowIsItsErrorNamingTheEncodings) {
  auto client = Connect();
  TrialSpec spec = RefiningSpec();
  spec.frames = static_cast<pong::v1::FrameEncoding>(99);
  auto result = RunTrial(client, spec);
  ASSERT_FALSE(result.ok());
  EXPECT_EQ(result.status().code(), p2p::StatusCode::kInvalidArgument);
  EXPECT_NE(result.status().message().find("FRAME_ENCODING_ROW_RUNS"), std::string::npos)
      << result.status().message();
}

TEST_F(Trial, AnotherAgentSeedGivesAnotherRun) {
  TrialSpec spec;
  spec.episodes = 2;
  spec.agent_seed = 8;
  const auto a = Run(spec).episodes;
  spec.agent_seed = 9;
  const auto b = Run(spec).episodes;
  ASSERT_EQ(a.size(), b.size());
  bool differs = false;
  for (size_t i = 0; i < a.size(); ++i) differs = differs || a[i].steps != b[i].steps;
  EXPECT_TRUE(differs);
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
    auto result = RunTrial(client, spec,
                           [&](const EpisodeRecord&, const learning::RefinementReport* refinement) {
                             ++calls;
                             EXPECT_EQ(refinement, nullptr);
                           });
    ASSERT_TRUE(result.ok()) << AgentKindName(c.kind) << ": " << result.status().message();
    ASSERT_EQ(result->episodes.size(), 2u);
    EXPECT_FALSE(result->refinement.has_value());
    EXPECT_EQ(calls, 2);
    for (const auto& r : result->episodes) {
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
  spec.variable = learning::Variable::Diff("y_q", "y_p");
  auto records = RunTrial(client, spec);
  ASSERT_FALSE(records.ok());
  EXPECT_EQ(records.status().code(), p2p::StatusCode::kNotFound);
  EXPECT_NE(records.status().message().find("y_l - y_p"), std::string::npos);
  auto worlds = client.ListWorlds();
  ASSERT_TRUE(worlds.ok());
  EXPECT_EQ(worlds->worlds_size(), 0);
}

TEST_F(Trial, LearnedWeightsAreSavedAndLoadedIntoTheNextTrial) {
  const std::string path = pong::testing::UniqueTempPath("runtime_net_test_weights.txt").string();
  TrialSpec spec;
  spec.kind = AgentKind::kQualDerived;
  spec.episodes = 2;
  spec.save_weights = path;
  ASSERT_EQ(Run(spec).episodes.size(), 2u);
  learning::SarsaLambda saved(30);
  ASSERT_TRUE(saved.LoadWeights(path).ok());
  bool learned = false;  // y_l - y_p (variable 6) has features 18-20; nothing else is enabled
  for (int f = 0; f < 30; ++f) {
    for (int a = 0; a < kNumActions; ++a) {
      const bool nonzero = saved.weight(f, ActionFromIndex(a)) != 0.0;
      if (f >= 18 && f <= 20) {
        learned = learned || nonzero;
      } else {
        EXPECT_FALSE(nonzero) << f;
      }
    }
  }
  EXPECT_TRUE(learned);
  spec.load_weights = path;
  spec.save_weights.clear();
  EXPECT_EQ(Run(spec).episodes.size(), 2u);
  spec.kind = AgentKind::kTileDerived;
  auto client = Connect();
  EXPECT_EQ(RunTrial(client, spec).status().code(), p2p::StatusCode::kInvalidArgument);
  spec.kind = AgentKind::kFull;
  spec.load_weights = path + ".missing";
  EXPECT_EQ(RunTrial(client, spec).status().code(), p2p::StatusCode::kNotFound);
  std::remove(path.c_str());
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
