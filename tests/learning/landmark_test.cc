// Unit tests of learned landmarks (landmarks.h, landmark_agent.h): the qualitative values over
// several landmarks, the test of the action's effect, the split search on made-up histograms
// (one where the best action changes with the value, one where only the reward's rate does),
// the feature layout and its splits, and the agent on the hand-made tracking environment.

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "agent/learning/environment.h"
#include "agent/learning/episode.h"
#include "agent/learning/landmark_agent.h"
#include "agent/learning/landmarks.h"
#include "agent/learning/qualitative.h"
#include "agent/learning/qualitative_agent.h"
#include "pong/common/rng.h"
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

TEST(ChiSquaredTail, OneAndTwoDegreesOfFreedom) {
  EXPECT_NEAR(ChiSquaredTail(3.841458820694124, 1), 0.05, 1e-9);
  EXPECT_NEAR(ChiSquaredTail(5.991464547107979, 2), 0.05, 1e-12);
  EXPECT_EQ(ChiSquaredTail(0, 1), 1.0);
  EXPECT_EQ(ChiSquaredTail(0, 2), 1.0);
}

ReturnMoments Moments(std::initializer_list<double> returns) {
  ReturnMoments m;
  for (double r : returns) m.Add(r);
  return m;
}

TEST(TestActionEffect, TheInteractionOfSideAndActionByHand) {
  const size_t up = static_cast<size_t>(ActionIndex(Action::kUp));
  const size_t down = static_cast<size_t>(ActionIndex(Action::kDown));
  ActionMoments below{}, above{};
  below[up] = Moments({1, 3});    // mean 2
  below[down] = Moments({0, 2});  // mean 1
  above[up] = Moments({3, 5});    // mean 4: up gains 2 across the cut
  above[down] = Moments({4, 6});  // mean 5: down gains 4
  // D = (2, 4), h = (1, 1): the interaction's sum of squares 2 around their mean 3; the pooled
  // within-cell variance 8 / (8 - 4) = 2; statistic 1 with 1 degree of freedom.
  const ActionEffectTest test = TestActionEffect(below, above);
  EXPECT_EQ(test.df, 1);
  EXPECT_DOUBLE_EQ(test.statistic, 1.0);
  EXPECT_NEAR(test.p, std::erfc(std::sqrt(0.5)), 1e-12);
  // Steps correlated as returns discounted by 0.9 are: 19 times the variance, 1/19 of it.
  EXPECT_DOUBLE_EQ(ReturnInflation(0.9), 19.0);
  EXPECT_DOUBLE_EQ(TestActionEffect(below, above, 19.0).statistic, 1.0 / 19);

  // Every action gains the same across the cut: a shift of the level, no effect of the action.
  above[up] = Moments({4, 6});
  above[down] = Moments({3, 5});
  EXPECT_EQ(TestActionEffect(below, above).statistic, 0.0);
  EXPECT_EQ(TestActionEffect(below, above).p, 1.0);

  // One action alone on both sides: nothing to compare it with.
  above[down] = {};
  EXPECT_EQ(TestActionEffect(below, above).df, 0);
}

// Steps over values -20 .. 20 (0.5 apart), `per_value` times each, the actions in turn; a
// step's return is ret(value, action) plus a deterministic jitter of +-0.25, and one step in
// `every` is rewarded when rewarded(value).
template <class R, class F>
ReturnHistogram MakeHistogram(R ret, F rewarded, int per_value = 60, int every = 4) {
  ReturnHistogram h(1.0, 1.0);  // independent steps
  int n = 0;
  for (double v = -20; v <= 20; v += 0.5) {
    for (int k = 0; k < per_value; ++k, ++n) {
      const Action a = ActionFromIndex(n % kNumActions);
      const double jitter = (n / kNumActions) % 2 == 0 ? 0.25 : -0.25;
      h.Add(v, a, ret(v, a) + jitter, rewarded(v) && n % every == 0);
    }
  }
  return h;
}

// The return of the action that follows the best action's regime: up pays below `edge`, down
// from `edge` on (steady in between).
auto BestActionChangesAt(double edge) {
  return [edge](double v, Action a) {
    const bool up_pays = v < edge;
    if (a == Action::kSteady) return 0.5;
    return (a == Action::kUp) == up_pays ? 1.0 : 0.0;
  };
}

TEST(ReturnHistogram, FindsWhereTheActionsEffectChanges) {
  const LandmarkConfig config;
  const double zero[] = {0.0};
  const auto h = MakeHistogram(BestActionChangesAt(8), [](double) { return true; });
  const auto split = h.BestSplit(zero, config);
  ASSERT_TRUE(split.has_value());
  EXPECT_EQ(split->landmark, 8.0);
  EXPECT_EQ(split->df, 2);
  EXPECT_LT(split->p_adjusted, config.significance);
  // Nothing left to split on either side of 8.
  const double two[] = {0.0, 8.0};
  EXPECT_FALSE(h.BestSplit(two, config).has_value());
}

TEST(ReturnHistogram, NoSplitWhereOnlyTheRewardsRateChanges) {
  const LandmarkConfig config;
  const double zero[] = {0.0};
  // From 8 on every step is rewarded and every action's return is 1 higher (below, one step
  // in four and no more): where the reward's rate changes, but not what the action does.
  const auto level = [](double v, Action a) {
    return BestActionChangesAt(100)(v, a) + (v >= 8 ? 1.0 : 0.0);
  };
  const auto h = MakeHistogram(
      level, [](double v) { return v >= 8; }, 60, 1);
  EXPECT_FALSE(h.BestSplit(zero, config).has_value());
  // Rewarded steps too few in the interval (4 < min_events = 5), or none at all.
  EXPECT_FALSE(MakeHistogram(
                   BestActionChangesAt(8), [](double v) { return v == 10 || v == 12; }, 2, 1)
                   .BestSplit(zero, config)
                   .has_value());
  EXPECT_FALSE(ReturnHistogram(1.0, 1.0).BestSplit(zero, config).has_value());
}

TEST(ReturnHistogram, SplitsWithinTheIntervalsLandmarksLeave) {
  const LandmarkConfig config;
  // Up pays for |v| < 10 and down beyond: with 0 alone either side can be split; the cut
  // at -10 comes first (ties of equal tests go to the smaller value), then 10.
  const auto ret = [](double v, Action a) {
    return BestActionChangesAt(10)(std::abs(v) + (v < 0 ? 0.5 : 0.0), a);
  };
  const auto h = MakeHistogram(ret, [](double) { return true; });
  const double zero[] = {0.0};
  const auto first = h.BestSplit(zero, config);
  ASSERT_TRUE(first.has_value());
  const double two[] = {0.0, first->landmark};
  const auto second = h.BestSplit(two, config);
  ASSERT_TRUE(second.has_value());
  EXPECT_EQ(std::min(first->landmark, second->landmark), -9.0);
  EXPECT_EQ(std::max(first->landmark, second->landmark), 10.0);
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

// A world in which the agent's action does not move what it sees: x wanders in [-20, 20]
// by +-0.5 a step, y is +100 or -100 afresh each step, z stays 0 (so x - z is x), 200 steps an
// episode (truncated). Each step's reward is reward(x, y, action) of the state the action was
// taken in.
class ContextEnvironment final : public Environment {
 public:
  using Reward = double (*)(double x, double y, Action a);
  ContextEnvironment(uint64_t seed, Reward reward_of) : rng_(seed), reward_of_(reward_of) {}

  const std::vector<std::string>& surface_variable_names() const override { return names_; }
  p2p::Status Reset(std::optional<uint64_t> seed) override {
    if (seed) rng_ = p2p::Rng(*seed);
    values_[0] = 0.5 * static_cast<double>(rng_.UniformInt(81)) - 20;
    values_[1] = rng_.Bernoulli(0.5) ? 100 : -100;
    steps_ = 0;
    reward_ = 0;
    end_ = EpisodeEnd::kContinuing;
    return p2p::Status::Ok();
  }
  p2p::Status Step(Action action) override {
    reward_ = reward_of_(values_[0], values_[1], action);
    values_[0] = std::clamp(values_[0] + (rng_.Bernoulli(0.5) ? 0.5 : -0.5), -20.0, 20.0);
    values_[1] = rng_.Bernoulli(0.5) ? 100 : -100;
    if (++steps_ >= 200) end_ = EpisodeEnd::kTruncated;
    return p2p::Status::Ok();
  }
  std::span<const double> surface_values() const override { return values_; }
  double reward() const override { return reward_; }
  EpisodeEnd end() const override { return end_; }

 private:
  std::vector<std::string> names_ = {"x", "y", "z"};
  std::vector<double> values_ = {0, 0, 0};
  p2p::Rng rng_;
  Reward reward_of_;
  int steps_ = 0;
  double reward_ = 0;
  EpisodeEnd end_ = EpisodeEnd::kContinuing;
};

// The right action earns 1, the others -1: steady while y > 0; otherwise up below x = 8 and
// down from 8 on. 0 cannot express the best policy, a landmark of x at 8 can.
double BestActionFlipsAtEight(double x, double y, Action a) {
  const Action right = y > 0 ? Action::kSteady : (x < 8 ? Action::kUp : Action::kDown);
  return a == right ? 1.0 : -1.0;
}
// The same with up paying everywhere, and every action earning 1 more from x = 8 on: the
// reward's rate changes at 8, what the action does there does not.
double OnlyTheRateChangesAtEight(double x, double y, Action a) {
  return BestActionFlipsAtEight(-20, y, a) + (x >= 8 ? 1.0 : 0.0);
}

// The landmarks the agent learned of `variable` after `episodes` episodes in `env`.
std::vector<double> Learned(LandmarkAgent& agent, Environment& env, int episodes,
                            const std::string& variable) {
  for (int e = 0; e < episodes; ++e) EXPECT_TRUE(RunEpisode(env, agent).ok());
  std::vector<double> values;
  for (const LearnedLandmark& l : agent.learned()) {
    EXPECT_LT(l.split.p_adjusted, agent.features().config().significance);
    if (l.variable == variable) values.push_back(l.split.landmark);
  }
  return values;
}

TEST(LandmarkAgent, LearnsALandmarkWhereTheBestActionChanges) {
  int near_eight = 0;
  for (uint64_t seed = 1; seed <= 4; ++seed) {
    ContextEnvironment env(seed, BestActionFlipsAtEight);
    LandmarkAgent agent(env.surface_variable_names(), seed + 100);
    for (int e = 0; e < 20; ++e) ASSERT_TRUE(RunEpisode(env, agent).ok());
    // Up and down trade places at x = 8: x - z = 8, or x - y = 108 where y = -100 (the only y
    // where up and down are the right actions). Only those two variables say where x is.
    ASSERT_FALSE(agent.learned().empty()) << "seed " << seed;
    bool near = false;
    for (const LearnedLandmark& l : agent.learned()) {
      ASSERT_TRUE(l.variable == "x - z" || l.variable == "x - y") << l.variable;
      EXPECT_LT(l.split.p_adjusted, agent.features().config().significance);
      const double x = l.variable == "x - z" ? l.split.landmark : l.split.landmark - 100;
      near = near || std::abs(x - 8) <= 1;
    }
    near_eight += near ? 1 : 0;
  }
  EXPECT_GE(near_eight, 3);
}

TEST(LandmarkAgent, LearnsNoLandmarkWhereOnlyTheRewardsRateChanges) {
  for (uint64_t seed = 1; seed <= 4; ++seed) {
    ContextEnvironment env(seed, OnlyTheRateChangesAtEight);
    LandmarkAgent agent(env.surface_variable_names(), seed + 100);
    EXPECT_TRUE(Learned(agent, env, 20, "x - z").empty()) << "seed " << seed;
  }
}

TEST(LandmarkAgent, LearnsNoLandmarkWhereZeroExpressesTheBestPolicy) {
  // The tracking environment: follow the puck, the sign of y_l - y_p says how.
  for (uint64_t seed = 1; seed <= 8; ++seed) {
    TrackingEnvironment env(seed);
    LandmarkAgent agent(env.surface_variable_names(), seed + 100);
    for (int e = 0; e < 30; ++e) ASSERT_TRUE(RunEpisode(env, agent).ok());
    EXPECT_TRUE(agent.learned().empty()) << "seed " << seed;
    EXPECT_EQ(agent.VariablesInUse(),
              QualitativeAgent(env.surface_variable_names(), 1).VariablesInUse());
  }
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
  ContextEnvironment env(2, BestActionFlipsAtEight);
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
    ContextEnvironment env(seed, BestActionFlipsAtEight);
    LandmarkAgent agent(env.surface_variable_names(), seed);
    for (int e = 0; e < 20; ++e) (void)RunEpisode(env, agent);
    return agent.learned();
  };
  EXPECT_FALSE(run(4).empty());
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
