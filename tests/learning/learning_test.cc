// Unit tests of bootstrap::learning: discovery (Table II), the qualitative map, the feature
// set, one Sarsa(lambda) step by hand, terminal and truncated steps, weights files, the tile
// coder and its hash table, and representation refinement on a hand-made environment.

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <limits>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <Eigen/Core>

#include "agent/learning/derived_variables.h"
#include "agent/learning/episode.h"
#include "agent/learning/index_hash_table.h"
#include "agent/learning/qualitative.h"
#include "agent/learning/qualitative_agent.h"
#include "agent/learning/qualitative_feature_set.h"
#include "agent/learning/random_agent.h"
#include "agent/learning/refinement.h"
#include "agent/learning/sarsa_lambda.h"
#include "agent/learning/tile_coder.h"
#include "agent/learning/tile_coding_agent.h"
#include "pong/common/rng.h"
#include "tests/learning/allocation_counter.h"
#include "tests/learning/tracking_environment.h"
#include "tests/support/temp_path.h"

namespace bootstrap::learning {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// The surface variables of the puck's and the left paddle's y.
const Variable kY_p = Variable::Surface("y_p");
const Variable kY_l = Variable::Surface("y_l");

ActiveFeatures Features(std::initializer_list<int> indices, int capacity = 8) {
  ActiveFeatures f(capacity);
  for (int i : indices) f.Add(i);
  return f;
}

std::vector<int> Indices(const ActiveFeatures& f) {
  return {f.indices().begin(), f.indices().end()};
}

// --- Discovery -----------------------------------------------------------------------------

TEST(DerivedVariables, TableTwoFromTheFourSurfaceVariables) {
  const DerivedVariables derived({"y_l", "y_r", "x_p", "y_p"});
  const std::vector<std::string> expected = {"d(y_l)",    "d(y_r)",    "d(x_p)",    "d(y_p)",
                                             "y_l - y_r", "y_l - x_p", "y_l - y_p", "y_r - x_p",
                                             "y_r - y_p", "x_p - y_p"};
  EXPECT_EQ(derived.names(), expected);
  // The same set as the paper's Table II, whatever the order.
  const std::set<std::string> table_two = {"d(x_p)",    "d(y_p)",    "d(y_l)",    "d(y_r)",
                                           "y_l - x_p", "y_l - y_p", "y_l - y_r", "y_r - x_p",
                                           "y_r - y_p", "x_p - y_p"};
  EXPECT_EQ(std::set<std::string>(derived.names().begin(), derived.names().end()), table_two);
  EXPECT_EQ(derived.Find(Variable::Diff("y_l", "y_p")), 6);
  EXPECT_FALSE(derived.Find(Variable::Diff("y_p", "y_l")).has_value());
}

TEST(DerivedVariables, NamesFollowTheSurfaceVariables) {
  const DerivedVariables derived({"a", "b", "c", "d", "e"});
  EXPECT_EQ(derived.size(), 5 + 10);
  EXPECT_EQ(derived.names()[0], "d(a)");
  EXPECT_EQ(derived.names()[5], "a - b");
  EXPECT_EQ(derived.names()[14], "d - e");
}

TEST(DerivedVariables, DerivativesAreBackwardDifferences) {
  DerivedVariables derived({"y_l", "y_r", "x_p", "y_p"});
  derived.BeginEpisode();
  const double frame1[] = {100, 100, 150, 90};
  derived.Update(frame1);
  auto v = derived.values();
  for (int i = 0; i < 4; ++i) EXPECT_TRUE(std::isnan(v[static_cast<size_t>(i)])) << i;
  EXPECT_DOUBLE_EQ(v[4], 0);    // y_l - y_r
  EXPECT_DOUBLE_EQ(v[5], -50);  // y_l - x_p
  EXPECT_DOUBLE_EQ(v[6], 10);   // y_l - y_p
  EXPECT_DOUBLE_EQ(v[9], 60);   // x_p - y_p
  const double frame2[] = {98, 98, 153, 90.5};
  derived.Update(frame2);
  v = derived.values();
  EXPECT_DOUBLE_EQ(v[0], -2);   // d(y_l)
  EXPECT_DOUBLE_EQ(v[2], 3);    // d(x_p)
  EXPECT_DOUBLE_EQ(v[3], 0.5);  // d(y_p)
  EXPECT_DOUBLE_EQ(v[6], 7.5);  // y_l - y_p
  // A new episode forgets the previous frame.
  derived.BeginEpisode();
  derived.Update(frame2);
  EXPECT_TRUE(std::isnan(derived.values()[0]));
}

TEST(DerivedVariables, AnUntrackedObjectMakesItsVariablesNaN) {
  DerivedVariables derived({"y_l", "y_r", "x_p", "y_p"});
  const double seen[] = {100, 100, 150, 90};
  const double lost[] = {100, 100, kNaN, kNaN};
  derived.Update(seen);
  derived.Update(lost);
  auto v = derived.values();
  EXPECT_DOUBLE_EQ(v[0], 0);      // d(y_l)
  EXPECT_TRUE(std::isnan(v[2]));  // d(x_p)
  EXPECT_DOUBLE_EQ(v[4], 0);      // y_l - y_r
  EXPECT_TRUE(std::isnan(v[6]));  // y_l - y_p
  derived.Update(seen);           // reacquired: its first frame again
  EXPECT_TRUE(std::isnan(derived.values()[2]));
  EXPECT_DOUBLE_EQ(derived.values()[6], 10);
}

// --- Qualitative state ---------------------------------------------------------------------

TEST(Qualitative, MapsAroundTheLandmarkZeroWithItsTolerance) {
  const double tol = QualitativeConfig{}.tolerance;
  EXPECT_EQ(tol, 0.25);
  EXPECT_EQ(Qualify(0.0, tol), Qual::kZero);   // at
  EXPECT_EQ(Qualify(0.2, tol), Qual::kZero);   // within, above
  EXPECT_EQ(Qualify(-0.2, tol), Qual::kZero);  // within, below
  EXPECT_EQ(Qualify(0.25, tol), Qual::kZero);  // the tolerance itself is [0]
  EXPECT_EQ(Qualify(-0.25, tol), Qual::kZero);
  EXPECT_EQ(Qualify(0.5, tol), Qual::kPos);   // above
  EXPECT_EQ(Qualify(-0.5, tol), Qual::kNeg);  // below
  EXPECT_EQ(Qualify(150.0, tol), Qual::kPos);
  EXPECT_EQ(Qualify(-150.0, tol), Qual::kNeg);
  EXPECT_EQ(Qualify(0.1, 0.0), Qual::kPos);  // zero tolerance: only exact 0 is [0]
  EXPECT_EQ(QualName(Qual::kNeg), "[-]");
  EXPECT_FALSE(QualitativeConfig{-1}.Validate().ok());
}

TEST(QualitativeFeatureSet, OneFeatureOfThreePerVariableNoneForNaN) {
  QualitativeFeatureSet set(4);
  EXPECT_EQ(set.num_features(), 12);
  ActiveFeatures out = set.MakeBuffer();
  const double values[] = {-3, 0, kNaN, 7};
  set.Compute(values, out);
  EXPECT_EQ(Indices(out), (std::vector<int>{0 * 3 + 0, 1 * 3 + 1, 3 * 3 + 2}));
  set.set_enabled(1, false);
  set.Compute(values, out);
  EXPECT_EQ(Indices(out), (std::vector<int>{0, 11}));
  EXPECT_EQ(set.num_enabled(), 3);
  set.EnableAll();
  EXPECT_EQ(set.num_enabled(), 4);
}

// --- Sarsa(lambda) -------------------------------------------------------------------------

TEST(SarsaLambda, OneStepAndATerminalStepByHand) {
  SarsaLambda sarsa(4);  // alpha 0.01, gamma 0.9, lambda 0.9
  sarsa.set_weight(0, Action::kUp, 0.5);
  sarsa.set_weight(1, Action::kUp, -0.2);
  sarsa.set_weight(2, Action::kUp, 0.05);
  sarsa.set_weight(2, Action::kDown, 0.3);
  sarsa.set_weight(3, Action::kSteady, 0.1);
  p2p::Rng rng(7);

  // s0 = {0, 1}: Q = (0.3, 0, 0) -> up.
  ASSERT_EQ(sarsa.BeginEpisode(Features({0, 1}), rng), Action::kUp);
  // r = 1, s1 = {2, 3}: Q(s1) = (0.05, 0.3, 0.1) -> down.
  // e(0,up) = e(1,up) = 1; delta = 1 - 0.3 + 0.9 * 0.3 = 0.97.
  ASSERT_EQ(sarsa.Step(1.0, Features({2, 3}), rng), Action::kDown);
  const double d1 = 1 - (0.5 - 0.2) + 0.9 * 0.3;
  double w0u = 0.5 + 0.01 * d1, w1u = -0.2 + 0.01 * d1, w2d = 0.3, w3d = 0.0;
  EXPECT_NEAR(sarsa.weight(0, Action::kUp), w0u, 1e-12);
  EXPECT_NEAR(sarsa.weight(1, Action::kUp), w1u, 1e-12);
  EXPECT_NEAR(sarsa.trace(0, Action::kUp), 0.81, 1e-12);
  EXPECT_NEAR(sarsa.trace(1, Action::kUp), 0.81, 1e-12);
  EXPECT_EQ(sarsa.trace(2, Action::kDown), 0.0);

  // r = 0, s2 = {0}: Q(s2) = (w0u, 0, 0) -> up. e(2,down) = e(3,down) = 1.
  ASSERT_EQ(sarsa.Step(0.0, Features({0}), rng), Action::kUp);
  const double d2 = 0 - (w2d + w3d) + 0.9 * w0u;
  w0u += 0.01 * d2 * 0.81;
  w1u += 0.01 * d2 * 0.81;
  w2d += 0.01 * d2 * 1.0;
  w3d += 0.01 * d2 * 1.0;
  EXPECT_NEAR(sarsa.weight(0, Action::kUp), w0u, 1e-12);
  EXPECT_NEAR(sarsa.weight(1, Action::kUp), w1u, 1e-12);
  EXPECT_NEAR(sarsa.weight(2, Action::kDown), w2d, 1e-12);
  EXPECT_NEAR(sarsa.weight(3, Action::kDown), w3d, 1e-12);
  EXPECT_NEAR(sarsa.trace(0, Action::kUp), 0.6561, 1e-12);
  EXPECT_NEAR(sarsa.trace(2, Action::kDown), 0.81, 1e-12);

  // Terminal: r = -1, no bootstrap. e(0,up) = 0.6561 + 1; delta = -1 - Q(s2, up).
  sarsa.Terminate(-1.0);
  const double d3 = -1 - w0u;
  EXPECT_NEAR(sarsa.weight(0, Action::kUp), w0u + 0.01 * d3 * 1.6561, 1e-12);
  EXPECT_NEAR(sarsa.weight(1, Action::kUp), w1u + 0.01 * d3 * 0.6561, 1e-12);
  EXPECT_NEAR(sarsa.weight(2, Action::kDown), w2d + 0.01 * d3 * 0.81, 1e-12);
  EXPECT_NEAR(sarsa.weight(3, Action::kDown), w3d + 0.01 * d3 * 0.81, 1e-12);
  EXPECT_EQ(sarsa.weight(2, Action::kUp), 0.05);  // never eligible
  EXPECT_EQ(sarsa.weight(3, Action::kSteady), 0.1);

  // A new episode starts with cleared traces.
  sarsa.BeginEpisode(Features({1}), rng);
  EXPECT_EQ(sarsa.trace(0, Action::kUp), 0.0);
  EXPECT_EQ(sarsa.trace(2, Action::kDown), 0.0);
}

TEST(SarsaLambda, TruncationBootstrapsTerminationDoesNot) {
  auto run = [](bool truncate) {
    SarsaLambda sarsa(3);
    sarsa.set_weight(0, Action::kDown, 0.4);
    sarsa.set_weight(1, Action::kSteady, 2.0);
    p2p::Rng rng(1);
    EXPECT_EQ(sarsa.BeginEpisode(Features({0}), rng), Action::kDown);
    if (truncate) {
      sarsa.Truncate(1.0, Features({1, 2}), rng);
    } else {
      sarsa.Terminate(1.0);
    }
    return sarsa.weight(0, Action::kDown);
  };
  // Truncated: delta = 1 - 0.4 + 0.9 * max_b Q(s', b) = 1 - 0.4 + 0.9 * 2.
  EXPECT_NEAR(run(true), 0.4 + 0.01 * (1 - 0.4 + 0.9 * 2.0), 1e-12);
  // Terminal: delta = 1 - 0.4.
  EXPECT_NEAR(run(false), 0.4 + 0.01 * (1 - 0.4), 1e-12);
}

TEST(SarsaLambda, GreedyTiesAreBrokenBySeededRandomness) {
  const SarsaLambda sarsa(2);  // all weights 0: a three-way tie
  std::set<Action> seen;
  for (uint64_t seed = 0; seed < 50; ++seed) {
    p2p::Rng a(seed), b(seed);
    const Action first = sarsa.GreedyAction(Features({0}), a);
    EXPECT_EQ(first, sarsa.GreedyAction(Features({0}), b));
    seen.insert(first);
  }
  EXPECT_EQ(seen.size(), 3u);
  SarsaLambda biased(2);
  biased.set_weight(1, Action::kSteady, 1e-9);
  p2p::Rng rng(3);
  for (int i = 0; i < 20; ++i) EXPECT_EQ(biased.GreedyAction(Features({1}), rng), Action::kSteady);
}

TEST(SarsaLambda, ActionValuesAddTheActiveFeaturesInTheirOrder) {
  // Floating-point addition is not associative: a run is reproducible only if every Q(s, b)
  // adds its weights in one fixed order, that of the active features.
  SarsaLambda sarsa(3);
  sarsa.set_weight(0, Action::kDown, 1e16);
  sarsa.set_weight(1, Action::kDown, 1.0);
  sarsa.set_weight(2, Action::kDown, -1e16);
  sarsa.set_weight(1, Action::kSteady, 0.5);
  const ActionValues q012 = sarsa.Values(Features({0, 1, 2}));
  EXPECT_EQ(q012[ActionIndex(Action::kDown)], (1e16 + 1.0) + -1e16);  // 1e16 + 1 rounds to 1e16
  EXPECT_EQ(q012[ActionIndex(Action::kSteady)], 0.5);
  EXPECT_EQ(q012[ActionIndex(Action::kUp)], 0.0);
  EXPECT_EQ(sarsa.Values(Features({0, 2, 1}))[ActionIndex(Action::kDown)], (1e16 + -1e16) + 1.0);
}

class WeightsFile : public ::testing::Test {
 protected:
  std::string path_ = pong::testing::UniqueTempPath("learning_test_weights.txt").string();
  void TearDown() override { std::remove(path_.c_str()); }
  void Write(const std::string& text) { std::ofstream(path_) << text; }
};

TEST_F(WeightsFile, RoundTripsExactly) {
  SarsaLambda a(2);
  a.set_weight(0, Action::kUp, 0.1);
  a.set_weight(1, Action::kSteady, -1.0 / 3.0);
  ASSERT_TRUE(a.SaveWeights(path_).ok());
  SarsaLambda b(2);
  ASSERT_TRUE(b.LoadWeights(path_).ok());
  for (int f = 0; f < 2; ++f) {
    for (int k = 0; k < kNumActions; ++k) {
      EXPECT_EQ(a.weight(f, ActionFromIndex(k)), b.weight(f, ActionFromIndex(k)));
    }
  }
}

TEST_F(WeightsFile, IsTheDocumentedTextOneLinePerFeature) {
  SarsaLambda a(2);
  a.set_weight(0, Action::kUp, 0.1);
  a.set_weight(1, Action::kSteady, -1.0 / 3.0);
  ASSERT_TRUE(a.SaveWeights(path_).ok());
  std::ifstream in(path_);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(text,
            "p2p-sarsa-lambda-weights v1\n"
            "features 2 actions 3\n"
            "0.10000000000000001 0 0\n"
            "0 0 -0.33333333333333331\n");
}

TEST_F(WeightsFile, BadFilesGiveClearErrorsAndLeaveTheWeights) {
  SarsaLambda s(2);
  s.set_weight(0, Action::kUp, 5);
  EXPECT_EQ(s.LoadWeights(path_ + ".missing").code(), p2p::StatusCode::kNotFound);
  Write("hello\n");
  auto st = s.LoadWeights(path_);
  EXPECT_EQ(st.code(), p2p::StatusCode::kDataLoss);
  EXPECT_NE(st.message().find("not a Sarsa(lambda) weights file"), std::string::npos);
  Write("p2p-sarsa-lambda-weights v1\nfeatures 3 actions 3\n0 0 0\n0 0 0\n0 0 0\n");
  EXPECT_EQ(s.LoadWeights(path_).code(), p2p::StatusCode::kInvalidArgument);
  Write("p2p-sarsa-lambda-weights v1\nfeatures 2 actions 3\n0 0 0\n");
  st = s.LoadWeights(path_);
  EXPECT_EQ(st.code(), p2p::StatusCode::kDataLoss);
  EXPECT_NE(st.message().find("line 4"), std::string::npos);
  Write("p2p-sarsa-lambda-weights v1\nfeatures 2 actions 3\n0 0 x\n0 0 0\n");
  EXPECT_EQ(s.LoadWeights(path_).code(), p2p::StatusCode::kDataLoss);
  EXPECT_EQ(s.weight(0, Action::kUp), 5);
}

// --- Tile coding ---------------------------------------------------------------------------

TEST(TileCoder, NegativeInputsUseFloorDivisionAsTiles3) {
  // tiles3 with 4 tilings, width 1: -0.3 -> q = floor(-1.2) = -2; tiling t coords
  // (t, (-2 + t) // 4) = (0,-1) (1,-1) (2,0) (3,0).  0.1 -> q = 0: (0,0) (1,0) (2,0) (3,0).
  TileCoder coder({.num_tilings = 4, .tile_widths = {1.0}, .memory_size = 64});
  ActiveFeatures tiles = coder.MakeBuffer();
  const double a[] = {-0.3};
  coder.Tiles(a, tiles);
  EXPECT_EQ(Indices(tiles), (std::vector<int>{0, 1, 2, 3}));
  const double b[] = {0.1};
  coder.Tiles(b, tiles);
  EXPECT_EQ(Indices(tiles), (std::vector<int>{4, 5, 2, 3}));
  // -0.1 -> q = -1: (0,-1) (1,0) (2,0) (3,0); truncating division would merge it with 0.1.
  const double c[] = {-0.1};
  coder.Tiles(c, tiles);
  EXPECT_EQ(Indices(tiles), (std::vector<int>{0, 5, 2, 3}));
  EXPECT_EQ(coder.table().count(), 6);
  // Tile widths scale the input: -3 at width 10 is -0.3 tiles.
  TileCoder wide({.num_tilings = 4, .tile_widths = {10.0}, .memory_size = 64});
  const double d[] = {-3.0};
  wide.Tiles(d, tiles);
  EXPECT_EQ(Indices(tiles), (std::vector<int>{0, 1, 2, 3}));
}

TEST(TileCoder, TilingsAreDisplacedByOddMultiplesPerDimension) {
  // 2 tilings: tiling 1's coords are (1, (qx + 1) // 2, (qy + 3) // 2).
  TileCoder coder({.num_tilings = 2, .tile_widths = {1.0, 1.0}, .memory_size = 64});
  ActiveFeatures t1 = coder.MakeBuffer(), t2 = coder.MakeBuffer();
  const double p[] = {0.2, 0.2};  // q = (0, 0): (0,0,0) (1,0,1)
  const double q[] = {0.2, 0.6};  // q = (0, 1): (0,0,0) (1,0,2)
  const double r[] = {0.6, 0.2};  // q = (1, 0): (0,0,0) (1,1,1)
  coder.Tiles(p, t1);
  coder.Tiles(q, t2);
  EXPECT_EQ(t1.indices()[0], t2.indices()[0]);
  EXPECT_NE(t1.indices()[1], t2.indices()[1]);
  coder.Tiles(r, t2);
  EXPECT_EQ(t1.indices()[0], t2.indices()[0]);
  EXPECT_NE(t1.indices()[1], t2.indices()[1]);
  EXPECT_EQ(coder.table().count(), 4);
}

TEST(IndexHashTable, DenseIndicesThenCollisionsNoOverflow) {
  IndexHashTable iht(3);
  const int64_t a[] = {0, -1}, b[] = {1, 5}, c[] = {0, -1, 2}, d[] = {7, 7};
  EXPECT_EQ(iht.GetIndex(a), 0);
  EXPECT_EQ(iht.GetIndex(b), 1);
  EXPECT_EQ(iht.GetIndex(a), 0);
  EXPECT_EQ(iht.GetIndex(c), 2);  // a longer tuple is a different key
  EXPECT_EQ(iht.count(), 3);
  EXPECT_EQ(iht.overfull_count(), 0);
  const int full = iht.GetIndex(d);  // full: a colliding index, counted, not stored
  EXPECT_GE(full, 0);
  EXPECT_LT(full, 3);
  EXPECT_EQ(iht.GetIndex(d), full);
  EXPECT_EQ(iht.count(), 3);
  EXPECT_EQ(iht.overfull_count(), 2);
  EXPECT_EQ(iht.GetIndex(b), 1);  // stored tuples keep their indices
}

TEST(TileCodingAgent, ResolvesSurfaceAndDerivedInputs) {
  auto surface = TileCodingAgent::Create({"y_l", "y_r", "x_p", "y_p"}, {kY_p, kY_l}, 1);
  ASSERT_TRUE(surface.ok());
  EXPECT_EQ((*surface)->VariablesInUse(), (std::vector<std::string>{"y_p", "y_l"}));
  EXPECT_NEAR((*surface)->learner().config().alpha, 0.01 / 8, 1e-15);
  auto derived =
      TileCodingAgent::Create({"y_l", "y_r", "x_p", "y_p"}, {Variable::Diff("y_l", "y_p")}, 1);
  ASSERT_TRUE(derived.ok());
  auto bad = TileCodingAgent::Create({"y_l", "y_p"}, {Variable::Surface("y_x")}, 1);
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().code(), p2p::StatusCode::kNotFound);
}

// --- A hand-made environment ---------------------------------------------------------------

using testing::TrackingEnvironment;

// Derived variables of {y_l, y_p, z}: d(y_l), d(y_p), d(z), y_l - y_p, y_l - z, y_p - z.
constexpr int kDz = 2;
constexpr int kPaddleMinusPuck = 3;

// A policy that tracks the puck on y_l - y_p ([+]: paddle below the puck -> up), plus an
// always-up bias on d(z)[0], which is active in every state but an episode's first.
void SetTrackingPolicy(QualitativeAgent& agent, bool with_bias) {
  SarsaLambda& s = agent.learner();
  s.set_weight(QualitativeFeatureSet::FeatureIndex(kPaddleMinusPuck, Qual::kPos), Action::kUp, 1);
  s.set_weight(QualitativeFeatureSet::FeatureIndex(kPaddleMinusPuck, Qual::kNeg), Action::kDown, 1);
  s.set_weight(QualitativeFeatureSet::FeatureIndex(kPaddleMinusPuck, Qual::kZero), Action::kSteady,
               1);
  if (with_bias) {
    s.set_weight(QualitativeFeatureSet::FeatureIndex(kDz, Qual::kZero), Action::kUp, 0.5);
  }
}

TEST(RunEpisode, CountsHitsStepsReturnAndTheCap) {
  TrackingEnvironment env(5);
  QualitativeAgent agent(env.surface_variable_names(), 1);
  SetTrackingPolicy(agent, true);
  agent.set_learning(false);
  auto stats = RunEpisode(env, agent);
  ASSERT_TRUE(stats.ok());
  EXPECT_EQ(stats->steps, 1000);
  EXPECT_EQ(stats->hits, 20);
  EXPECT_EQ(stats->episode_return, 20);
  EXPECT_TRUE(stats->reached_cap);

  RandomAgent random(3);
  stats = RunEpisode(env, random);
  ASSERT_TRUE(stats.ok());
  EXPECT_FALSE(stats->reached_cap);
  EXPECT_EQ(stats->episode_return, stats->hits - 1);
  EXPECT_EQ(stats->steps % 50, 0);
}

TEST(Refinement, LeaveOneInRemovesAnAlwaysZeroVariable) {
  TrackingEnvironment env(11);
  QualitativeAgent agent(env.surface_variable_names(), 2);
  SetTrackingPolicy(agent, true);
  auto report = Refine(env, agent, RefinementMethod::kLeaveOneIn, {}, 1);
  ASSERT_TRUE(report.ok()) << report.status().message();
  ASSERT_EQ(report->contributions.size(), 6u);
  EXPECT_EQ(report->evaluation_episodes, 6 * 3);
  EXPECT_EQ(report->contributions[kDz].variable, "d(z)");
  EXPECT_FALSE(report->contributions[kDz].kept);
  EXPECT_LT(report->contributions[kDz].mean_hits, 5);
  EXPECT_EQ(report->contributions[kPaddleMinusPuck].variable, "y_l - y_p");
  EXPECT_TRUE(report->contributions[kPaddleMinusPuck].kept);
  EXPECT_EQ(report->contributions[kPaddleMinusPuck].mean_hits, 20);
  EXPECT_FALSE(report->kept_all_fallback);
  EXPECT_FALSE(agent.enabled(kDz));
  EXPECT_TRUE(agent.enabled(kPaddleMinusPuck));
  EXPECT_EQ(agent.VariablesInUse(), report->kept);
  EXPECT_TRUE(agent.learning());  // restored
}

TEST(Refinement, LeaveOneOutKeepsOnlyWhatThePolicyNeeds) {
  TrackingEnvironment env(12);
  QualitativeAgent agent(env.surface_variable_names(), 3);
  SetTrackingPolicy(agent, false);  // d(z) has no weight: removing it changes nothing
  auto report = Refine(env, agent, RefinementMethod::kLeaveOneOut, {}, 1);
  ASSERT_TRUE(report.ok()) << report.status().message();
  EXPECT_FALSE(report->contributions[kDz].kept);
  EXPECT_EQ(report->contributions[kDz].mean_hits, 20);
  EXPECT_TRUE(report->contributions[kPaddleMinusPuck].kept);
  EXPECT_LT(report->contributions[kPaddleMinusPuck].mean_hits, 5);
  EXPECT_EQ(report->kept, (std::vector<std::string>{"y_l - y_p"}));
}

TEST(Refinement, KeepsEverythingWhenEveryVariableWouldGo) {
  TrackingEnvironment env(13);
  QualitativeAgent agent(env.surface_variable_names(), 4);  // all weights 0: random ties
  const RefinementConfig config{.threshold_hits = 21, .evaluation_episodes = 1};
  auto report = Refine(env, agent, RefinementMethod::kLeaveOneIn, config, 1);
  ASSERT_TRUE(report.ok());
  EXPECT_TRUE(report->kept_all_fallback);
  EXPECT_EQ(report->kept.size(), 6u);
  EXPECT_FALSE(
      Refine(env, agent, RefinementMethod::kLeaveOneIn, {.evaluation_episodes = 0}, 1).ok());
}

TEST(Refinement, EvaluatesEveryVariableOnTheSameReseededEpisodes) {
  TrackingEnvironment env(14);
  QualitativeAgent agent(env.surface_variable_names(), 5);
  SetTrackingPolicy(agent, false);
  ASSERT_TRUE(Refine(env, agent, RefinementMethod::kLeaveOneIn, {}, 77).ok());
  ASSERT_EQ(env.reset_seeds.size(), 6u * 3u);
  for (size_t i = 0; i < env.reset_seeds.size(); ++i) {
    EXPECT_EQ(env.reset_seeds[i], p2p::DeriveSeed(77, "evaluation", i % 3)) << i;
  }
}

TEST(Refinement, TriggersOnceAtTheThreshold) {
  const RefinementConfig config;
  EXPECT_FALSE(ShouldRefine(4, false, config));
  EXPECT_TRUE(ShouldRefine(5, false, config));
  EXPECT_FALSE(ShouldRefine(9, true, config));
}

TEST(QualitativeAgent, LearnsToTrackOnTheHandMadeEnvironment) {
  // Sarsa(lambda) from zero weights: late episodes hit more than early ones.
  double early = 0, late = 0;
  for (uint64_t seed = 1; seed <= 4; ++seed) {
    TrackingEnvironment env(seed);
    QualitativeAgent agent(env.surface_variable_names(), seed + 100);
    for (int e = 0; e < 30; ++e) {
      auto stats = RunEpisode(env, agent);
      ASSERT_TRUE(stats.ok());
      if (e < 10) early += stats->hits;
      if (e >= 20) late += stats->hits;
    }
  }
  EXPECT_GT(late, early);
}

TEST(QualitativeAgent, EnableOnlyAndSameSeedSameRun) {
  TrackingEnvironment env(1);
  QualitativeAgent agent(env.surface_variable_names(), 1);
  EXPECT_TRUE(agent.EnableOnly(Variable::Diff("y_l", "y_p")).ok());
  EXPECT_EQ(agent.VariablesInUse(), (std::vector<std::string>{"y_l - y_p"}));
  EXPECT_EQ(agent.EnableOnly(Variable::Diff("y_r", "y_p")).code(), p2p::StatusCode::kNotFound);

  auto run = [](uint64_t seed) {
    TrackingEnvironment e(seed);
    QualitativeAgent a(e.surface_variable_names(), seed);
    std::vector<int> steps;
    steps.reserve(10);
    for (int i = 0; i < 10; ++i) steps.push_back(RunEpisode(e, a)->steps);
    return steps;
  };
  EXPECT_EQ(run(9), run(9));
}

TEST(AllocationCounter, SeesAHeapAllocation) {
  const testing::AllocationCounter counter;
  auto v = std::make_unique<std::vector<double>>(100);
  EXPECT_GE(counter.count(), 2);
}

TEST(AllocationCounter, SeesEigensAllocations) {
  const testing::AllocationCounter counter;
  Eigen::ArrayXXd a = Eigen::ArrayXXd::Constant(64, 3, 1.5);
  EXPECT_EQ(a.sum(), 288);
  EXPECT_GE(counter.count(), 1);
}

TEST(Agents, LearningEpisodesAllocateNothingPerStep) {
  TrackingEnvironment env(21);
  env.reset_seeds.reserve(64);  // the stand-in's own bookkeeping, not the agents'
  QualitativeAgent qualitative(env.surface_variable_names(), 1);
  auto tiles = TileCodingAgent::Create(env.surface_variable_names(), {kY_p, kY_l}, 1);
  ASSERT_TRUE(tiles.ok());
  RandomAgent random(1);
  for (Agent* agent : std::initializer_list<Agent*>{&qualitative, tiles->get(), &random}) {
    ASSERT_TRUE(RunEpisode(env, *agent).ok());  // warm up
    int steps = 0;
    int64_t allocations = 0;
    {
      const testing::AllocationCounter counter;
      for (int e = 0; e < 5; ++e) {
        auto stats = RunEpisode(env, *agent);
        steps += stats.ok() ? stats->steps : 0;
      }
      allocations = counter.count();
    }
    EXPECT_GT(steps, 0);
    EXPECT_EQ(allocations, 0) << "over " << steps << " steps";
  }
}

}  // namespace
}  // namespace bootstrap::learning
