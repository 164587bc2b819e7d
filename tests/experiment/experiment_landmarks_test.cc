// `experiment landmarks`: its arms (fixed and learned landmarks on the default world and the
// centre band), its comparisons in both directions, the manifest round trip, and the report of
// the landmarks learned per trial, read back from trials.csv's rows.

#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "agent/analysis/trial_table.h"
#include "agent/experiment/experiment_config.h"
#include "agent/experiment/experiment_summary.h"
#include "agent/experiment/landmark_report.h"

namespace bootstrap::experiment {
namespace {

using runtime::AgentKind;

TEST(Landmarks, FixedAndLearnedArmsOnTheDefaultWorldAndTheCentreBand) {
  const ExperimentConfig config = DefaultConfig(ExperimentKind::kLandmarks);
  EXPECT_EQ(config.trials, 50);
  EXPECT_EQ(config.episodes, 30);
  ASSERT_TRUE(config.Validate().ok());
  std::vector<std::string> names;
  for (const Arm& arm : config.arms) names.push_back(arm.name);
  EXPECT_EQ(names, (std::vector<std::string>{"fixed/default", "learned/default",
                                             "fixed/centre-band-0.5", "learned/centre-band-0.5"}));
  EXPECT_EQ(config.arms[0].kind, AgentKind::kFull);
  EXPECT_EQ(config.arms[1].kind, AgentKind::kLandmarks);
  EXPECT_TRUE(config.arms[1].world_overrides.empty());
  EXPECT_DOUBLE_EQ(MakeTrialSpec(config, config.arms[3], 0).world_overrides.centre_band.value(),
                   0.5);
  // Trial k of every arm meets the same seeds.
  EXPECT_EQ(MakeTrialSpec(config, config.arms[0], 4).world_seed,
            MakeTrialSpec(config, config.arms[3], 4).world_seed);

  auto back = ConfigFromManifest(ManifestJson(config));
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_EQ(back->arms, config.arms);
  EXPECT_EQ(ParseExperimentKind("landmarks").value(), ExperimentKind::kLandmarks);
}

TEST(Landmarks, ComparesLearnedAndFixedBothWaysPerWorld) {
  const ExperimentConfig config = DefaultConfig(ExperimentKind::kLandmarks);
  std::vector<std::string> claims;
  for (const auto& c : PaperComparisons(config)) {
    claims.push_back(c.better + " > " + c.worse + " " + std::to_string(c.first_episode) + "-" +
                     std::to_string(c.last_episode));
  }
  EXPECT_EQ(claims, (std::vector<std::string>{
                        "learned/default > fixed/default 21-30",
                        "fixed/default > learned/default 21-30",
                        "learned/centre-band-0.5 > fixed/centre-band-0.5 21-30",
                        "fixed/centre-band-0.5 > learned/centre-band-0.5 21-30",
                        "learned/default > fixed/default 1-30",
                        "fixed/default > learned/default 1-30",
                        "learned/centre-band-0.5 > fixed/centre-band-0.5 1-30",
                        "fixed/centre-band-0.5 > learned/centre-band-0.5 1-30",
                    }));
  const auto settings = Settings(config);
  ASSERT_EQ(settings.size(), 2u);
  EXPECT_EQ(settings[1].name, "centre-band-0.5");
  EXPECT_EQ(settings[1].arms.size(), 2u);
}

TEST(LandmarkReport, ParsesTheNamesAndReportsTheLastEpisodesLandmarks) {
  const auto plain = ParseLandmarkName("d(y_l)");
  ASSERT_TRUE(plain.has_value());
  EXPECT_EQ(plain->variable, "d(y_l)");
  EXPECT_EQ(plain->landmarks, (std::vector<double>{0.0}));
  const auto named = ParseLandmarkName("y_l - y_p {-7.5 0 8}");
  ASSERT_TRUE(named.has_value());
  EXPECT_EQ(named->variable, "y_l - y_p");
  EXPECT_EQ(named->landmarks, (std::vector<double>{-7.5, 0.0, 8.0}));
  EXPECT_FALSE(ParseLandmarkName("y_l - y_p {x}").has_value());
  EXPECT_FALSE(ParseLandmarkName("y_l - y_p {1 2").has_value());

  const ExperimentConfig config = DefaultConfig(ExperimentKind::kLandmarks);
  const auto row = [](const std::string& agent, int trial, int episode,
                      std::vector<std::string> variables) {
    analysis::TrialRow r;
    r.agent = agent;
    r.trial = trial;
    r.record.episode = episode;
    r.record.variables = std::move(variables);
    return r;
  };
  const std::vector<analysis::TrialRow> rows = {
      row("learned/centre-band-0.5", 0, 2, {"d(y_l)", "y_l - y_p {-8 0 8}"}),
      row("learned/centre-band-0.5", 0, 1, {"d(y_l)", "y_l - y_p {0 8}"}),
      row("learned/centre-band-0.5", 1, 2, {"d(y_l)", "y_l - y_p {0 7}"}),
      row("fixed/centre-band-0.5", 0, 2, {"d(y_l)", "y_l - y_p"}),
  };
  const auto report = LandmarkReport(config, rows);
  ASSERT_TRUE(report.contains("learned/centre-band-0.5"));
  EXPECT_FALSE(report.contains("fixed/centre-band-0.5"));
  const auto& band = report["learned/centre-band-0.5"];
  ASSERT_EQ(band["trials"].size(), 2u);
  EXPECT_EQ(band["trials"][0]["landmarks"]["y_l - y_p"], nlohmann::json({-8.0, 0.0, 8.0}));
  EXPECT_FALSE(band["trials"][0]["landmarks"].contains("d(y_l)"));
  const auto& v = band["variables"]["y_l - y_p"];
  EXPECT_EQ(v["trials"], 2);
  EXPECT_EQ(v["learned"], nlohmann::json::parse(R"([{"trials":1,"value":-8.0},
      {"trials":1,"value":7.0},{"trials":1,"value":8.0}])"));
  EXPECT_EQ(report["learned/default"]["trials"].size(), 0u);
}

}  // namespace
}  // namespace bootstrap::experiment
