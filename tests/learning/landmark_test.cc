// Unit tests of learned landmarks (landmarks.h, landmark_agent.h): the qualitative values over
// several landmarks, the G-test, the split search on made-up histograms, the feature layout
// and its splits, and the agent on the hand-made tracking environment.

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "agent/learning/episode.h"
#include "agent/learning/landmark_agent.h"
#include "agent/learning/landmarks.h"
#include "agent/learning/qualitative.h"
#include "agent/learning/qualitative_agent.h"
#include "tests/learning/tracking_environment.h"

namespace bootstrap::learning {
namespace {

using testing::TrackingEnvironment;

TEST(QualitativeIndex, TheLandmarkZeroAloneIsMinusZeroPlus) {
  const double zero[] = {0.0};
  for (double v : {-3.0, -0.26, -0.25, 0.0, 0.25, 0.26, 7.0}) {
    EXPECT_EQ(QualitativeIndex(zero, v, 0.25), static_cast<int>(Qualify(v, 0.25))) << v;
  }
}

TEST(QualitativeIndex, PointsAndIntervalsInOrder) {
  const double l[] = {-8.0, 0.0, 8.0};
  EXPECT_EQ(QualitativeIndex(l, -20, 0.25), 0);
  EXPECT_EQ(QualitativeIndex(l, -8.1, 0.25), 1);
  EXPECT_EQ(QualitativeIndex(l, -4, 0.25), 2);
  EXPECT_EQ(QualitativeIndex(l, 0, 0.25), 3);
  EXPECT_EQ(QualitativeIndex(l, 4, 0.25), 4);
  EXPECT_EQ(QualitativeIndex(l, 8.25, 0.25), 5);
  EXPECT_EQ(QualitativeIndex(l, 8.5, 0.25), 6);
}

TEST(GStatistic, ZeroForEqualRatesAndTheChiSquaredTail) {
  EXPECT_DOUBLE_EQ(GStatistic(100, 10, 300, 30), 0.0);
  EXPECT_EQ(GStatistic(0, 0, 100, 5), 0.0);
  // 2 x 2 by hand: below 100 steps 0 events, above 100 steps 10 events. E = 5 events each side.
  const double expected =
      2 * (10 * std::log(10.0 / 5) + 100 * std::log(100.0 / 95) + 90 * std::log(90.0 / 95));
  EXPECT_NEAR(GStatistic(100, 0, 100, 10), expected, 1e-12);
  EXPECT_NEAR(ChiSquared1Tail(3.841458820694124), 0.05, 1e-9);
  EXPECT_EQ(ChiSquared1Tail(0), 1.0);
}

// Steps over values -20 .. 20 (0.5 apart), each value `per_value` times; a step is rewarded
// one time in `every` when rewarded(value).
template <class F>
RewardHistogram MakeHistogram(F rewarded, int per_value = 40, int every = 4) {
  RewardHistogram h(1.0);
  int n = 0;
  for (double v = -20; v <= 20; v += 0.5) {
    for (int k = 0; k < per_value; ++k) h.Add(v, rewarded(v) && (n++ % every == 0));
  }
  return h;
}

TEST(RewardHistogram, FindsWhereTheRewardsProbabilityChanges) {
  const LandmarkConfig config;
  const double zero[] = {0.0};
  // Rewards only where the value is 7.5 or more.
  const auto h = MakeHistogram([](double v) { return v >= 7.5; });
  const auto split = h.BestSplit(zero, config);
  ASSERT_TRUE(split.has_value());
  EXPECT_EQ(split->landmark, 7.0);  // the edge between the bins [6, 7) and [7, 8): 7.5 in [7, 8)
  EXPECT_EQ(split->events_below, 0);
  EXPECT_GT(split->events_above, 0);
  EXPECT_LT(split->p_adjusted, config.significance);
  // The next split lies on the other side of the interval the landmark left: none here, the
  // rate above 7 is even and below it 0.
  const double two[] = {0.0, 7.0};
  EXPECT_FALSE(h.BestSplit(two, config).has_value());
}

TEST(RewardHistogram, NoSplitWhereTheRateIsEvenOrEventsAreFew) {
  const LandmarkConfig config;
  const double zero[] = {0.0};
  EXPECT_FALSE(MakeHistogram([](double) { return true; }).BestSplit(zero, config).has_value());
  // Four events in all: below min_events = 5.
  EXPECT_FALSE(MakeHistogram([](double v) { return v == 10 || v == 12; }, 2, 1)
                   .BestSplit(zero, config)
                   .has_value());
  EXPECT_FALSE(RewardHistogram(1.0).BestSplit(zero, config).has_value());
}

TEST(RewardHistogram, SplitsWithinTheIntervalsLandmarksLeave) {
  const LandmarkConfig config;
  // Rewarded where |v| >= 10: with 0 alone either side can be split; the bin [10, 11) is all
  // rewarded while [-10, -9) holds the rewarded -10 and the unrewarded -9.5, so the upper cut
  // is the sharper one.
  const auto h = MakeHistogram([](double v) { return std::abs(v) >= 10; });
  const double zero[] = {0.0};
  const auto first = h.BestSplit(zero, config);
  ASSERT_TRUE(first.has_value());
  EXPECT_EQ(first->landmark, 10.0);
  const double two[] = {0.0, 10.0};
  const auto second = h.BestSplit(two, config);
  ASSERT_TRUE(second.has_value());
  EXPECT_EQ(second->landmark, -9.0);
}

TEST(LandmarkFeatureSet, StartsAsTheQualitativeFeaturesAndSplitsInPlace) {
  LandmarkConfig config;
  config.max_learned = 2;
  LandmarkFeatureSet f(2, config);
  EXPECT_EQ(f.values_per_variable(), 7);
  EXPECT_EQ(f.num_features(), 14);
  auto active = f.MakeBuffer();
  const double values[] = {-3.0, std::numeric_limits<double>::quiet_NaN()};
  f.Compute(values, active);
  ASSERT_EQ(active.size(), 1);
  EXPECT_EQ(active.indices()[0], f.FeatureIndex(0, 0));  // [-]

  EXPECT_EQ(f.AddLandmark(0, 8.0), 2);   // splits (0, +inf), index 2
  EXPECT_EQ(f.AddLandmark(0, -8.0), 0);  // splits (-inf, 0), index 0
  EXPECT_FALSE(f.has_room(0));
  EXPECT_TRUE(f.has_room(1));
  EXPECT_EQ(std::vector<double>(f.landmarks(0).begin(), f.landmarks(0).end()),
            (std::vector<double>{-8.0, 0.0, 8.0}));
  const double at_four[] = {4.0, 1.0};
  f.Compute(at_four, active);
  EXPECT_EQ(active.indices()[0], f.FeatureIndex(0, 4));  // (0, 8)
  EXPECT_EQ(active.indices()[1], f.FeatureIndex(1, 2));  // [+] of variable 1
}

TEST(LandmarkName, ListsTheLandmarksOnlyWhenLearned) {
  const double zero[] = {0.0};
  const double three[] = {-7.5, 0.0, 16.0};
  EXPECT_EQ(LandmarkName("y_l - y_p", zero), "y_l - y_p");
  EXPECT_EQ(LandmarkName("y_l - y_p", three), "y_l - y_p {-7.5 0 16}");
}

TEST(LandmarkAgent, LearnsLandmarksOnlyOfTheVariableTheRewardDependsOn) {
  // The tracking environment's reward depends on y_l - y_p alone (|y_l - y_p| <= 15 at every
  // 50th step): whatever the agent learns lies on that variable, within the band where it
  // meets rewards. Where in the band depends on the policy (the reward comes at fixed steps,
  // and what the tracking paddle's offset is at those steps is the agent's doing).
  int learning = 0;
  for (uint64_t seed = 1; seed <= 8; ++seed) {
    TrackingEnvironment env(seed);
    LandmarkAgent agent(env.surface_variable_names(), seed + 100);
    for (int e = 0; e < 30; ++e) ASSERT_TRUE(RunEpisode(env, agent).ok());
    for (const LearnedLandmark& l : agent.learned()) {
      EXPECT_EQ(l.variable, "y_l - y_p") << "seed " << seed;
      EXPECT_LE(std::abs(l.split.landmark), 16) << "seed " << seed;
      EXPECT_LT(l.split.p_adjusted, agent.features().config().significance);
      EXPECT_EQ(l.split.events_below + l.split.events_above > 0, true);
    }
    learning += agent.learned().empty() ? 0 : 1;
    EXPECT_EQ(agent.VariablesInUse().size(), 6u);
  }
  EXPECT_GE(learning, 3);
}

TEST(LandmarkAgent, ActsAsTheQualitativeAgentUntilItLearnsALandmark) {
  // min_events beyond reach: no landmark is ever learned.
  LandmarkAgentConfig config;
  config.landmarks.min_events = 1'000'000;
  TrackingEnvironment a(5), b(5);
  LandmarkAgent landmarks(a.surface_variable_names(), 7, config);
  QualitativeAgent qualitative(b.surface_variable_names(), 7);
  for (int e = 0; e < 10; ++e) {
    const auto x = RunEpisode(a, landmarks);
    const auto y = RunEpisode(b, qualitative);
    ASSERT_TRUE(x.ok() && y.ok());
    EXPECT_EQ(*x, *y) << "episode " << e + 1;
  }
  EXPECT_TRUE(landmarks.learned().empty());
  EXPECT_EQ(landmarks.VariablesInUse(), qualitative.VariablesInUse());
}

TEST(LandmarkAgent, ASplitsPartsStartFromTheIntervalsWeightsAtLeastZero) {
  TrackingEnvironment env(2);
  LandmarkAgent agent(env.surface_variable_names(), 3);
  // Until the first landmark: it is learned at an episode's end, after that episode's updates.
  for (int e = 0; e < 30 && agent.learned().empty(); ++e) ASSERT_TRUE(RunEpisode(env, agent).ok());
  ASSERT_FALSE(agent.learned().empty());
  const LearnedLandmark& l = agent.learned().front();
  int v = 0;
  while (agent.derived().names()[static_cast<size_t>(v)] != l.variable) ++v;
  const auto& f = agent.features();
  const auto landmarks = f.landmarks(v);
  int j = 0;
  while (landmarks[static_cast<size_t>(j)] != l.split.landmark) ++j;
  // The three parts of the split interval (below, the landmark at index 2j + 1, above) hold
  // the same weights, each at least 0.
  const int below = 2 * j;
  for (int a = 0; a < kNumActions; ++a) {
    const Action action = ActionFromIndex(a);
    const double w = agent.learner().weight(f.FeatureIndex(v, below), action);
    EXPECT_GE(w, 0.0);
    EXPECT_EQ(agent.learner().weight(f.FeatureIndex(v, below + 1), action), w);
    EXPECT_EQ(agent.learner().weight(f.FeatureIndex(v, below + 2), action), w);
  }
}

TEST(LandmarkAgent, SameSeedSameLandmarks) {
  auto run = [](uint64_t seed) {
    TrackingEnvironment env(seed);
    LandmarkAgent agent(env.surface_variable_names(), seed);
    for (int e = 0; e < 20; ++e) (void)RunEpisode(env, agent);
    return agent.learned();
  };
  EXPECT_EQ(run(4), run(4));
}

TEST(LandmarkConfig, RejectsBadValues) {
  EXPECT_TRUE(LandmarkConfig{}.Validate().ok());
  LandmarkConfig c;
  c.bin_width = 0.5;  // not above 2 * tolerance
  EXPECT_FALSE(c.Validate().ok());
  c = {};
  c.significance = 1;
  EXPECT_FALSE(c.Validate().ok());
  c = {};
  c.min_events = 0;
  EXPECT_FALSE(c.Validate().ok());
}

}  // namespace
}  // namespace bootstrap::learning
