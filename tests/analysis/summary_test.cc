#include "agent/analysis/summary.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace bootstrap::analysis {
namespace {

// t_{0.975, 2}, the 95% two-sided quantile of Student's t with 2 degrees of freedom (tables).
constexpr double kT975Df2 = 4.30265272974946385;

TrialRow Row(const std::string& agent, int trial, int episode, int hits,
             std::vector<std::string> variables = {"a", "b"}) {
  TrialRow row;
  row.agent = agent;
  row.trial = trial;
  row.world_seed = 100 + static_cast<uint64_t>(trial);
  row.agent_seed = 200 + static_cast<uint64_t>(trial);
  row.record.episode = episode;
  row.record.hits = hits;
  row.record.steps = 100 * hits + 10;
  row.record.episode_return = hits - 1;
  row.record.variables = std::move(variables);
  return row;
}

// Three trials of two episodes: "good" hits {3,5}, {4,6}, {5,7} (its last episode reaches the
// cap), "bad" {1,1}, {0,2}, {2,0}; "partial" ran trials 0 and 2 only.
std::vector<TrialRow> Rows() {
  std::vector<TrialRow> rows = {
      Row("good", 0, 1, 3),    Row("good", 0, 2, 5),       Row("good", 1, 1, 4),
      Row("good", 1, 2, 6),    Row("good", 2, 1, 5),       Row("good", 2, 2, 7),
      Row("bad", 0, 1, 1),     Row("bad", 0, 2, 1, {"a"}), Row("bad", 1, 1, 0),
      Row("bad", 1, 2, 2, {}), Row("bad", 2, 1, 2),        Row("bad", 2, 2, 0, {}),
      Row("partial", 0, 1, 0), Row("partial", 0, 2, 0),    Row("partial", 2, 1, 1),
      Row("partial", 2, 2, 1),
  };
  rows[5].record.reached_cap = true;
  return rows;
}

SummarySpec Spec() {
  SummarySpec spec;
  spec.experiment = "fig5";
  spec.trials = 3;
  spec.episodes = 2;
  spec.seed = 7;
  spec.seed_derivation = "trial k: seed + k";
  spec.world_config = {{"max_steps", 1000}};
  spec.agents = {{"good", "full", ""}, {"bad", "random", ""}, {"partial", "single", "y_l - y_p"}};
  spec.comparisons = {{"good", "bad", 1, 2}, {"good", "bad", 2, 2}, {"good", "partial", 1, 2}};
  return spec;
}

TEST(Summary, RecordsTheSpec) {
  const auto s = BuildSummary(Spec(), Rows());
  EXPECT_EQ(s["experiment"], "fig5");
  EXPECT_EQ(s["trials"], 3);
  EXPECT_EQ(s["trials_included"], 3);
  EXPECT_EQ(s["episodes"], 2);
  EXPECT_EQ(s["seed"], 7);
  EXPECT_EQ(s["seed_derivation"], "trial k: seed + k");
  EXPECT_EQ(s["world_config"]["max_steps"], 1000);
  EXPECT_EQ(s["agent_order"], nlohmann::json({"good", "bad", "partial"}));
  EXPECT_EQ(s["agents"]["partial"]["kind"], "single");
  EXPECT_EQ(s["agents"]["partial"]["variable"], "y_l - y_p");
  EXPECT_FALSE(s.contains("shard"));
  SummarySpec shard = Spec();
  shard.shard = "1/3";
  EXPECT_EQ(BuildSummary(shard, Rows())["shard"], "1/3");
}

TEST(Summary, PerEpisodeMeansAndIntervals) {
  const auto good = BuildSummary(Spec(), Rows())["agents"]["good"];
  EXPECT_EQ(good["trials"], 3);
  EXPECT_EQ(good["mean_hits"], nlohmann::json({4.0, 6.0}));
  // Each episode's hits have variance 1 over 3 trials: half width t_{0.975,2} sqrt(1/3).
  const double half = kT975Df2 * std::sqrt(1.0 / 3);
  EXPECT_NEAR(good["ci95_low"][0].get<double>(), 4 - half, 1e-12);
  EXPECT_NEAR(good["ci95_high"][1].get<double>(), 6 + half, 1e-12);
  // Per-trial means over both episodes: 4, 5, 6.
  EXPECT_DOUBLE_EQ(good["mean_hits_all_episodes"].get<double>(), 5.0);
  EXPECT_NEAR(good["ci95_all_episodes"][0].get<double>(), 5 - half, 1e-12);
  EXPECT_NEAR(good["ci95_all_episodes"][1].get<double>(), 5 + half, 1e-12);
}

TEST(Summary, CapsStepsAndVariables) {
  const auto agents = BuildSummary(Spec(), Rows())["agents"];
  EXPECT_EQ(agents["good"]["trials_reaching_cap"], 1);
  EXPECT_EQ(agents["bad"]["trials_reaching_cap"], 0);
  // good: 30 hits over 6 episodes of 100 * hits + 10 steps.
  EXPECT_DOUBLE_EQ(agents["good"]["mean_steps"].get<double>(), (3000.0 + 60) / 6);
  EXPECT_DOUBLE_EQ(agents["good"]["mean_variables_last_episode"].get<double>(), 2.0);
  EXPECT_DOUBLE_EQ(agents["bad"]["mean_variables_last_episode"].get<double>(), 1.0 / 3);
}

TEST(Summary, WelchAndPairedTests) {
  const auto comparisons = BuildSummary(Spec(), Rows())["comparisons"];
  ASSERT_EQ(comparisons.size(), 3u);
  const auto& all = comparisons[0];
  EXPECT_EQ(all["claim"], "good > bad (episodes 1-2)");
  EXPECT_EQ(all["episodes"], nlohmann::json({1, 2}));
  EXPECT_EQ(all["mean_better"], 5.0);
  EXPECT_EQ(all["mean_worse"], 1.0);
  EXPECT_EQ(all["n_better"], 3);
  // Per-trial means 4, 5, 6 against 1, 1, 1: se^2 = 1/3, t = 4 sqrt(3), df = 2; with df = 2
  // the upper tail is 1/2 - t / (2 sqrt(2 + t^2)).
  const double t = 4 * std::sqrt(3.0);
  const double tail = 0.5 - t / (2 * std::sqrt(2 + t * t));
  EXPECT_NEAR(all["t"].get<double>(), t, 1e-12);
  EXPECT_NEAR(all["df"].get<double>(), 2, 1e-12);
  EXPECT_NEAR(all["p_one_sided"].get<double>(), tail, 1e-12);
  EXPECT_NEAR(all["p_two_sided"].get<double>(), 2 * tail, 1e-12);
  EXPECT_TRUE(all["significant"].get<bool>());
  // Paired differences 3, 4, 5: mean 4, variance 1, the same t and df.
  EXPECT_NEAR(all["paired"]["t"].get<double>(), t, 1e-12);
  EXPECT_EQ(all["paired"]["df"], 2);
  EXPECT_NEAR(all["paired"]["p_one_sided"].get<double>(), tail, 1e-12);

  // Episode 2 alone: 5, 6, 7 against 1, 2, 0: se^2 = 2/3, df = 4.
  const auto& last = comparisons[1];
  EXPECT_EQ(last["claim"], "good > bad (episodes 2-2)");
  EXPECT_NEAR(last["t"].get<double>(), 5 / std::sqrt(2.0 / 3), 1e-12);
  EXPECT_NEAR(last["df"].get<double>(), 4, 1e-12);
}

TEST(Summary, NoPairingWhenTrialsDiffer) {
  const auto c = BuildSummary(Spec(), Rows())["comparisons"][2];
  EXPECT_EQ(c["n_better"], 3);
  EXPECT_EQ(c["n_worse"], 2);
  EXPECT_TRUE(c["t"].is_number());
  EXPECT_TRUE(c["paired"].is_null());
}

TEST(Summary, DegenerateTestsAreNull) {
  // Zero variance on both sides and different means: t is infinite, written as null.
  SummarySpec spec = Spec();
  spec.agents = {{"good", "full", ""}, {"bad", "random", ""}};
  spec.comparisons = {{"good", "bad", 1, 1}};
  std::vector<TrialRow> rows;
  for (int k = 0; k < 3; ++k) {
    for (int e = 1; e <= 2; ++e) {
      rows.push_back(Row("good", k, e, 4));
      rows.push_back(Row("bad", k, e, 1));
    }
  }
  const auto c = BuildSummary(spec, rows)["comparisons"][0];
  EXPECT_TRUE(c["t"].is_null());
  EXPECT_EQ(c["p_one_sided"], 0.0);
  EXPECT_TRUE(c["significant"].get<bool>());
  EXPECT_TRUE(c["paired"]["t"].is_null());
  // One trial is no sample: no test at all.
  rows.resize(4);
  const auto one = BuildSummary(spec, rows)["comparisons"][0];
  EXPECT_TRUE(one["p_one_sided"].is_null());
  EXPECT_FALSE(one["significant"].get<bool>());
}

TEST(Summary, RowOrderDoesNotMatter) {
  std::vector<TrialRow> reversed = Rows();
  std::reverse(reversed.begin(), reversed.end());
  EXPECT_EQ(BuildSummary(Spec(), reversed).dump(), BuildSummary(Spec(), Rows()).dump());
}

TEST(SummaryDeathTest, IncompleteTrialAborts) {
  std::vector<TrialRow> rows = Rows();
  rows.erase(rows.begin() + 3);  // good trial 1 episode 2
  EXPECT_DEATH(BuildSummary(Spec(), rows), "good trial 1 incomplete");
}

}  // namespace
}  // namespace bootstrap::analysis
