// Networked tests of the landmark learner (agent kind `landmarks`) against the real
// pong-server binary: on the centre-band world it learns a landmark of y_paddle - y_puck near
// the band's true edge, which the served world's effective config gives.

#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "agent/experiment/experiment_config.h"
#include "agent/experiment/landmark_report.h"
#include "agent/runtime/trial.h"
#include "pong/client/client.h"
#include "tests/support/test_client.h"

namespace bootstrap::runtime {
namespace {

class LandmarkNetTest : public pong::testing::SharedServerTest {};

// The centre-band world of `experiment landmarks`.
WorldOverrides CentreBand() { return experiment::LandmarkWorlds().at(1).overrides; }

// Within this many episodes the learner has its landmark (experiment landmarks at 50 trials:
// docs/RESULTS.md).
constexpr int kEpisodes = 30;
// How far from the band's edge: the learned landmark of y_l - y_p nearest it lay 0.5 to 3.5
// px off in 41 of 50 trials of experiment landmarks (trials 0 and 1 here: 1.5 and 3.5).
constexpr double kNearEdge = 4.0;

TEST_F(LandmarkNetTest, TheServedWorldHasTheBandItWasAskedFor) {
  auto client = Connect();
  auto spec = client.CreateWorld(ToProto(CentreBand()), 1);
  ASSERT_TRUE(spec.ok()) << spec.status().message();
  EXPECT_EQ(spec->config().centre_band(), 0.5);
  auto plain = client.CreateWorld(ToProto(WorldOverrides{}), 1);
  ASSERT_TRUE(plain.ok());
  EXPECT_EQ(plain->config().centre_band(), 0.0);
  (void)client.CloseWorld(spec->world_id());
  (void)client.CloseWorld(plain->world_id());
}

TEST_F(LandmarkNetTest, LearnsALandmarkNearTheBandsEdgeOnTheCentreBandWorld) {
  auto client = Connect();
  // The truth: a hit scores when the centres are centre_band * paddle_height / 2 apart or more.
  auto world = client.CreateWorld(ToProto(CentreBand()), 1);
  ASSERT_TRUE(world.ok()) << world.status().message();
  const double edge = world->config().centre_band() * world->config().paddle_height() / 2.0;
  (void)client.CloseWorld(world->world_id());
  ASSERT_EQ(edge, 7.5);

  for (int trial = 0; trial < 2; ++trial) {
    TrialSpec spec;
    spec.kind = AgentKind::kLandmarks;
    spec.episodes = kEpisodes;
    spec.world_seed = experiment::TrialWorldSeed(1, trial);
    spec.agent_seed = experiment::TrialAgentSeed(1, trial);
    spec.world_overrides = CentreBand();
    auto result = RunTrial(client, spec);
    ASSERT_TRUE(result.ok()) << result.status().message();
    ASSERT_EQ(result->episodes.size(), static_cast<size_t>(kEpisodes));
    std::optional<double> nearest;  // the learned landmark of y_l - y_p nearest the edge
    for (const std::string& text : result->episodes.back().variables) {
      const auto named = experiment::ParseLandmarkName(text);
      ASSERT_TRUE(named.has_value()) << text;
      if (named->variable != "y_l - y_p") continue;
      for (double l : named->landmarks) {
        if (l != 0 && (!nearest || std::abs(std::abs(l) - edge) < std::abs(*nearest - edge))) {
          nearest = std::abs(l);
        }
      }
    }
    ASSERT_TRUE(nearest.has_value()) << "trial " << trial << " learned no landmark of y_l - y_p";
    EXPECT_NEAR(*nearest, edge, kNearEdge) << "trial " << trial;
    // Each landmark is an event of the trial, after the episode it was learned after.
    int events = 0;
    for (const TrialEvent& e : result->events) {
      EXPECT_EQ(e.kind, "landmark");
      EXPECT_GE(e.episode, 1);
      EXPECT_LE(e.episode, kEpisodes);
      if (e.added == std::vector<std::string>{"y_l - y_p"}) ++events;
    }
    EXPECT_GE(events, 1) << "trial " << trial;
  }
}

}  // namespace
}  // namespace bootstrap::runtime
