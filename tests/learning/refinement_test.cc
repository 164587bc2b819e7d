// The readings of representation refinement (RefinementConfig's options) on a hand-made
// environment with two always-equal paddles, so that y_l - y_p and y_r - y_p are redundant.
#include "agent/learning/refinement.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "agent/learning/qualitative_agent.h"
#include "agent/learning/qualitative_feature_set.h"
#include "tests/learning/tracking_environment.h"

namespace bootstrap::learning {
namespace {

// The stand-in with two paddles that move together: y_l - y_p and y_r - y_p are equal.
testing::TrackingEnvironment TwoPaddleEnvironment(uint64_t seed) {
  return testing::TrackingEnvironment(seed, testing::TrackingEnvironment::Layout::kTwoPaddles);
}

// Derived variables of {y_l, y_r, y_p}: d(y_l), d(y_r), d(y_p), y_l - y_r, y_l - y_p, y_r - y_p.
constexpr int kLeftMinusPuck = 4;
constexpr int kRightMinusPuck = 5;
constexpr int kVariables = 6;

// Tracks the puck on y_l - y_p and on y_r - y_p alike: either alone is a good policy.
void SetRedundantPolicy(QualitativeAgent& agent) {
  SarsaLambda& s = agent.learner();
  for (int v : {kLeftMinusPuck, kRightMinusPuck}) {
    s.set_weight(QualitativeFeatureSet::FeatureIndex(v, Qual::kPos), Action::kUp, 1);
    s.set_weight(QualitativeFeatureSet::FeatureIndex(v, Qual::kNeg), Action::kDown, 1);
    s.set_weight(QualitativeFeatureSet::FeatureIndex(v, Qual::kZero), Action::kSteady, 1);
  }
}

TEST(RefinementReadings, DefaultsAreTodaysReading) {
  const RefinementConfig config;
  EXPECT_EQ(config.evaluation_episodes, 3);
  EXPECT_EQ(config.leave_one_out_baseline, LeaveOneOutBaseline::kRefined);
  EXPECT_FALSE(config.evaluation_counts_as_episodes);
  EXPECT_FALSE(config.reset_weights);
  EXPECT_EQ(config.redundancy_share, 0);
  EXPECT_TRUE(config.Validate().ok());
  EXPECT_FALSE(RefinementConfig{.redundancy_share = 1.5}.Validate().ok());
  EXPECT_FALSE(RefinementConfig{.redundancy_share = -0.1}.Validate().ok());
}

TEST(RefinementReadings, LeaveOneOutAgainstTheRefinedSetKeepsOneOfTwoRedundantVariables) {
  auto env = TwoPaddleEnvironment(21);
  QualitativeAgent agent(env.surface_variable_names(), 1);
  SetRedundantPolicy(agent);
  auto report = Refine(env, agent, RefinementMethod::kLeaveOneOut, {}, 1);
  ASSERT_TRUE(report.ok()) << report.status().message();
  EXPECT_FALSE(report->kept_all_fallback);
  EXPECT_EQ(report->kept, (std::vector<std::string>{"y_r - y_p"}));
}

TEST(RefinementReadings, LeaveOneOutAgainstTheFullSetRemovesBothRedundantVariables) {
  auto env = TwoPaddleEnvironment(21);
  QualitativeAgent agent(env.surface_variable_names(), 1);
  SetRedundantPolicy(agent);
  const RefinementConfig config{.leave_one_out_baseline = LeaveOneOutBaseline::kFull};
  auto report = Refine(env, agent, RefinementMethod::kLeaveOneOut, config, 1);
  ASSERT_TRUE(report.ok()) << report.status().message();
  // Without either one the other still tracks the puck, so each would go: nothing is left,
  // and the fallback keeps every variable.
  EXPECT_EQ(report->contributions[kLeftMinusPuck].mean_hits, 20);
  EXPECT_EQ(report->contributions[kRightMinusPuck].mean_hits, 20);
  EXPECT_TRUE(report->kept_all_fallback);
  EXPECT_EQ(report->kept.size(), static_cast<size_t>(kVariables));
}

TEST(RefinementReadings, EvaluationEpisodesPerVariableAreRunAndReported) {
  auto env = TwoPaddleEnvironment(22);
  QualitativeAgent agent(env.surface_variable_names(), 2);
  SetRedundantPolicy(agent);
  auto report = Refine(env, agent, RefinementMethod::kLeaveOneIn, {.evaluation_episodes = 1}, 1);
  ASSERT_TRUE(report.ok()) << report.status().message();
  EXPECT_EQ(static_cast<int>(env.reset_seeds.size()), kVariables);
  EXPECT_EQ(report->evaluation_episodes, kVariables);
  ASSERT_EQ(report->evaluations.size(), static_cast<size_t>(kVariables));
  // Leave-one-in evaluates each variable alone, in variable order.
  EXPECT_EQ(report->evaluations[kLeftMinusPuck].variables, (std::vector<std::string>{"y_l - y_p"}));
  EXPECT_EQ(report->evaluations[kLeftMinusPuck].stats.hits, 20);
}

TEST(RefinementReadings, EvaluationEpisodesCountAsTheNextEpisodesWhenAsked) {
  auto env = TwoPaddleEnvironment(23);
  QualitativeAgent agent(env.surface_variable_names(), 3);
  SetRedundantPolicy(agent);
  auto report = Refine(env, agent, RefinementMethod::kLeaveOneIn, {}, 1);
  ASSERT_TRUE(report.ok());
  ASSERT_EQ(report->evaluations.size(), static_cast<size_t>(3 * kVariables));
  // Refinement after episode 10 of 30: 18 evaluation episodes become episodes 11-28.
  const std::vector<EpisodeRecord> records = EvaluationRecords(*report, 10, 20);
  ASSERT_EQ(records.size(), 18u);
  EXPECT_EQ(records.front().episode, 11);
  EXPECT_EQ(records.back().episode, 28);
  for (size_t i = 0; i < records.size(); ++i) {
    EXPECT_EQ(static_cast<const EpisodeStats&>(records[i]), report->evaluations[i].stats);
    EXPECT_EQ(records[i].variables, report->evaluations[i].variables);
  }
  // After episode 25 of 30 only 5 places are left.
  EXPECT_EQ(EvaluationRecords(*report, 25, 5).size(), 5u);
  EXPECT_TRUE(EvaluationRecords(*report, 30, 0).empty());
}

TEST(RefinementReadings, WeightsAreKeptByDefaultAndResetWhenAsked) {
  const int feature = QualitativeFeatureSet::FeatureIndex(kLeftMinusPuck, Qual::kPos);
  for (bool reset : {false, true}) {
    auto env = TwoPaddleEnvironment(24);
    QualitativeAgent agent(env.surface_variable_names(), 4);
    SetRedundantPolicy(agent);
    auto report = Refine(env, agent, RefinementMethod::kLeaveOneIn, {.reset_weights = reset}, 1);
    ASSERT_TRUE(report.ok());
    EXPECT_EQ(agent.learner().weight(feature, Action::kUp), reset ? 0 : 1) << reset;
  }
}

TEST(RefinementReadings, RedundantVariablesAreDroppedOnlyWhenAsked) {
  {
    auto env = TwoPaddleEnvironment(25);
    QualitativeAgent agent(env.surface_variable_names(), 5);
    SetRedundantPolicy(agent);
    auto report = Refine(env, agent, RefinementMethod::kLeaveOneIn, {}, 1);
    ASSERT_TRUE(report.ok());
    EXPECT_EQ(report->kept, (std::vector<std::string>{"y_l - y_p", "y_r - y_p"}));
    EXPECT_TRUE(report->redundant.empty());
  }
  auto env = TwoPaddleEnvironment(25);
  QualitativeAgent agent(env.surface_variable_names(), 5);
  SetRedundantPolicy(agent);
  auto report = Refine(env, agent, RefinementMethod::kLeaveOneIn, {.redundancy_share = 0.99}, 1);
  ASSERT_TRUE(report.ok());
  // The paddles always agree, so y_r - y_p repeats y_l - y_p on every step.
  EXPECT_EQ(report->kept, (std::vector<std::string>{"y_l - y_p"}));
  EXPECT_EQ(report->redundant, (std::vector<std::string>{"y_r - y_p"}));
  EXPECT_FALSE(report->contributions[kRightMinusPuck].kept);
  EXPECT_TRUE(agent.enabled(kLeftMinusPuck));
  EXPECT_FALSE(agent.enabled(kRightMinusPuck));
}

// Leave-one-in from a kept set (RefineFrom, representation iteration).
constexpr int kLeftDerivative = 0;  // d(y_l), 0 weights: alone a constant policy

TEST(RefineFrom, AKeptSetThatStillReachesTheThresholdStaysAsItIs) {
  auto env = TwoPaddleEnvironment(21);
  QualitativeAgent agent(env.surface_variable_names(), 1);
  SetRedundantPolicy(agent);
  const int base[] = {kLeftMinusPuck};
  auto report = RefineFrom(env, agent, base, {}, 1);
  ASSERT_TRUE(report.ok()) << report.status().message();
  EXPECT_EQ(report->base, (std::vector<std::string>{"y_l - y_p"}));
  EXPECT_GE(report->base_mean_hits, 5);
  EXPECT_TRUE(report->contributions.empty());  // nothing else evaluated
  EXPECT_EQ(report->evaluation_episodes, 3);
  EXPECT_EQ(report->kept, (std::vector<std::string>{"y_l - y_p"}));
  EXPECT_EQ(agent.VariablesInUse(), report->kept);
}

TEST(RefineFrom, AKeptSetThatFallsShortAdmitsWhatMakesItReachTheThreshold) {
  auto env = TwoPaddleEnvironment(21);
  QualitativeAgent agent(env.surface_variable_names(), 1);
  SetRedundantPolicy(agent);
  agent.set_enabled(kRightMinusPuck, false);  // disabled: not a candidate
  const int base[] = {kLeftDerivative};
  auto report = RefineFrom(env, agent, base, {}, 1);
  ASSERT_TRUE(report.ok()) << report.status().message();
  EXPECT_LT(report->base_mean_hits, 5);
  // Every other enabled variable was evaluated with d(y_l): only y_l - y_p makes it reach 5.
  ASSERT_EQ(report->contributions.size(), 4u);
  for (const auto& c : report->contributions) {
    EXPECT_NE(c.variable, "y_r - y_p");
    EXPECT_EQ(c.kept, c.variable == "y_l - y_p") << c.variable;
  }
  EXPECT_EQ(report->evaluation_episodes, 15);
  EXPECT_EQ(report->kept, (std::vector<std::string>{"d(y_l)", "y_l - y_p"}));
  EXPECT_EQ(agent.VariablesInUse(), report->kept);
}

TEST(RefineFrom, KeepsTheKeptSetWhenNothingMakesItReachTheThreshold) {
  auto env = TwoPaddleEnvironment(21);
  QualitativeAgent agent(env.surface_variable_names(), 1);
  SetRedundantPolicy(agent);
  const int base[] = {kLeftDerivative, kLeftMinusPuck};
  const RefinementConfig unreachable{.threshold_hits = 21, .evaluation_episodes = 1};
  auto report = RefineFrom(env, agent, base, unreachable, 1);
  ASSERT_TRUE(report.ok()) << report.status().message();
  EXPECT_EQ(report->contributions.size(), static_cast<size_t>(kVariables - 2));
  EXPECT_FALSE(report->kept_all_fallback);
  EXPECT_EQ(report->kept, (std::vector<std::string>{"d(y_l)", "y_l - y_p"}));
}

}  // namespace
}  // namespace bootstrap::learning
