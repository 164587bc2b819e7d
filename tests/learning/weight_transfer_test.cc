// CarryWeights (weight_transfer.h): weights follow the variable they belong to, by name, when
// surface variables are added, dropped or reordered.
#include "agent/learning/weight_transfer.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <functional>
#include <string>
#include <vector>

#include "agent/learning/qualitative_feature_set.h"

namespace bootstrap::learning {
namespace {

// A distinct weight per (variable name, qual, action), so a misplaced copy shows.
double Tag(const std::string& name, int q, int a) {
  return static_cast<double>(std::hash<std::string>{}(name) % 1000) + 10 * q + a;
}

void Fill(QualitativeAgent& agent) {
  for (int v = 0; v < agent.num_variables(); ++v) {
    const std::string& name = agent.derived().names()[static_cast<size_t>(v)];
    for (int q = 0; q < kNumQuals; ++q) {
      for (int a = 0; a < kNumActions; ++a) {
        agent.learner().set_weight(QualitativeFeatureSet::FeatureIndex(v, static_cast<Qual>(q)),
                                   ActionFromIndex(a), Tag(name, q, a));
      }
    }
  }
}

TEST(WeightTransferTest, PersistingVariablesKeepTheirWeightsByName) {
  QualitativeAgent old_agent({"y_l", "y_r", "x_p", "y_p"}, 1);
  Fill(old_agent);
  // A second puck: six surface variables, so every DIFF after the fourth moves.
  QualitativeAgent new_agent({"y_l", "y_r", "x_p", "y_p", "x_p2", "y_p2"}, 2);
  const WeightTransfer t = CarryWeights(old_agent, new_agent);
  EXPECT_EQ(t.kept.size(), 10u);
  EXPECT_EQ(t.added.size(), 11u);
  EXPECT_TRUE(t.dropped.empty());
  for (int v = 0; v < new_agent.num_variables(); ++v) {
    const std::string& name = new_agent.derived().names()[static_cast<size_t>(v)];
    const bool kept = std::find(t.kept.begin(), t.kept.end(), name) != t.kept.end();
    for (int q = 0; q < kNumQuals; ++q) {
      for (int a = 0; a < kNumActions; ++a) {
        const double w = new_agent.learner().weight(
            QualitativeFeatureSet::FeatureIndex(v, static_cast<Qual>(q)), ActionFromIndex(a));
        EXPECT_EQ(w, kept ? Tag(name, q, a) : 0.0) << name << " q " << q << " a " << a;
      }
    }
  }
  EXPECT_NE(std::find(t.added.begin(), t.added.end(), "y_l - y_p2"), t.added.end());
}

TEST(WeightTransferTest, DroppedVariablesAreListedAndCompareCopiesNothing) {
  QualitativeAgent old_agent({"y_l", "y_r", "x_p", "y_p"}, 1);
  Fill(old_agent);
  QualitativeAgent new_agent({"y_l", "x_p", "y_p"}, 2);
  const WeightTransfer t = CompareVariables(old_agent, new_agent);
  EXPECT_EQ(t.kept, (std::vector<std::string>{"d(y_l)", "d(x_p)", "d(y_p)", "y_l - x_p",
                                              "y_l - y_p", "x_p - y_p"}));
  EXPECT_TRUE(t.added.empty());
  EXPECT_EQ(t.dropped, (std::vector<std::string>{"d(y_r)", "y_l - y_r", "y_r - x_p", "y_r - y_p"}));
  for (int f = 0; f < new_agent.learner().num_features(); ++f) {
    for (int a = 0; a < kNumActions; ++a) {
      EXPECT_EQ(new_agent.learner().weight(f, ActionFromIndex(a)), 0.0);
    }
  }
}

}  // namespace
}  // namespace bootstrap::learning
