// The experiments with settings: refinement-readings (one arm per agent and reading of
// refinement) and robustness (one arm per agent and world variant). Their arms, the trial
// specs the arms give (common random numbers across arms, the arm's reading and world), the
// manifest that makes resume and merge check them, summary.json's settings rows, and a tiny
// robustness run over the real trial runner with its perception survey, whole and sharded.

#include <filesystem>
#include <fstream>
#include <memory>
#include <set>
#include <sstream>
#include <type_traits>

#include <fmt/format.h>
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include "agent/cli/server_pool.h"
#include "agent/experiment/experiment_runner.h"
#include "agent/experiment/experiment_summary.h"
#include "agent/experiment/perception_survey.h"
#include "agent/learning/derived_variables.h"
#include "agent/runtime/interleaved_trial_worker.h"
#include "agent/runtime/trial.h"
#include "agent/runtime/trial_worker.h"
#include "tests/experiment/experiment_test_support.h"
#include "tests/support/temp_path.h"

namespace bootstrap::experiment {
namespace {

namespace fs = std::filesystem;
using runtime::AgentKind;

fs::path TempRoot(const std::string& name) {
  fs::path root = pong::testing::UniqueTempPath("experiment_settings_" + name);
  fs::remove_all(root);
  return root;
}

const Arm& ArmNamed(const ExperimentConfig& config, const std::string& name) {
  for (const Arm& arm : config.arms) {
    if (arm.name == name) return arm;
  }
  ADD_FAILURE() << "no arm " << name;
  return config.arms.front();
}

// A stand-in for runtime::RunTrial, a pure function of the spec: hits grow with the
// evaluation episodes of the reading, so each arm gives its own numbers.
p2p::Result<runtime::TrialResult> ReadingTrial(const runtime::TrialSpec& spec,
                                               const runtime::EpisodeCallback&) {
  runtime::TrialResult result;
  for (int e = 1; e <= spec.episodes; ++e) {
    EpisodeRecord r;
    r.episode = e;
    r.hits = static_cast<int>((spec.world_seed + static_cast<uint64_t>(e)) % 5) +
             (spec.kind == AgentKind::kFull ? 0 : spec.refinement.evaluation_episodes);
    r.steps = 100;
    result.episodes.push_back(r);
  }
  return result;
}

WorkerFactory ReadingWorkers() {
  return [](int) -> p2p::Result<std::unique_ptr<runtime::TrialWorker>> {
    return runtime::MakeSequentialWorker(ReadingTrial);
  };
}

TEST(RefinementReadings, OneArmPerAgentAndReadingWithFullOnce) {
  const ExperimentConfig config = DefaultConfig(ExperimentKind::kRefinementReadings);
  EXPECT_EQ(config.trials, DefaultTrials(ExperimentKind::kFig5));
  EXPECT_EQ(config.episodes, DefaultEpisodes(ExperimentKind::kFig5));
  std::vector<std::string> names;
  for (const Arm& arm : config.arms) names.push_back(arm.name);
  EXPECT_EQ(names, (std::vector<std::string>{"full", "loi/default", "loo/default", "loo/loo-full",
                                             "loi/eval-1", "loo/eval-1", "loi/eval-counted",
                                             "loo/eval-counted", "loi/reset", "loo/reset",
                                             "loi/redundant-0.95", "loo/redundant-0.95"}));
  ASSERT_TRUE(config.Validate().ok());

  const learning::RefinementConfig defaults;
  const Arm& loo_full = ArmNamed(config, "loo/loo-full");
  EXPECT_EQ(loo_full.refinement.leave_one_out_baseline, learning::LeaveOneOutBaseline::kFull);
  EXPECT_EQ(loo_full.refinement.evaluation_episodes, defaults.evaluation_episodes);
  EXPECT_EQ(ArmNamed(config, "loi/eval-1").refinement.evaluation_episodes, 1);
  EXPECT_TRUE(ArmNamed(config, "loo/eval-counted").refinement.evaluation_counts_as_episodes);
  EXPECT_TRUE(ArmNamed(config, "loi/reset").refinement.reset_weights);
  EXPECT_DOUBLE_EQ(ArmNamed(config, "loo/redundant-0.95").refinement.redundancy_share, 0.95);
  const Arm& loi_default = ArmNamed(config, "loi/default");
  EXPECT_EQ(loi_default.kind, AgentKind::kLeaveOneIn);
  EXPECT_EQ(loi_default.refinement.leave_one_out_baseline, defaults.leave_one_out_baseline);
  EXPECT_EQ(loi_default.refinement.evaluation_episodes, defaults.evaluation_episodes);
  EXPECT_FALSE(loi_default.refinement.reset_weights);
  EXPECT_EQ(loi_default.refinement.redundancy_share, 0);

  // The trial spec carries the arm's reading.
  const auto spec = MakeTrialSpec(config, ArmNamed(config, "loo/eval-1"), 3);
  EXPECT_EQ(spec.kind, AgentKind::kLeaveOneOut);
  EXPECT_EQ(spec.refinement.evaluation_episodes, 1);
}

TEST(Robustness, OneFullAndOneLoiArmPerVariantWithItsWorld) {
  ExperimentConfig config = DefaultConfig(ExperimentKind::kRobustness);
  EXPECT_EQ(config.trials, 50);
  ASSERT_EQ(config.arms.size(), 2 * WorldVariants().size());
  ASSERT_TRUE(config.Validate().ok());
  std::set<std::string> variants;
  for (const WorldVariant& v : WorldVariants()) {
    variants.insert(v.name);
    EXPECT_EQ(ArmNamed(config, "full/" + v.name).kind, AgentKind::kFull);
    EXPECT_EQ(ArmNamed(config, "loi/" + v.name).kind, AgentKind::kLeaveOneIn);
  }
  EXPECT_EQ(variants,
            (std::set<std::string>{"clean", "noise-0.001", "noise-0.003", "noise-0.01",
                                   "english-0.5", "random-x", "small-150x100", "large-450x300",
                                   "large-600x400", "paddles-15", "paddles-60"}));

  // The arm's world goes over the experiment's.
  config.world_overrides.max_steps = 400;
  const auto noisy = MakeTrialSpec(config, ArmNamed(config, "loi/noise-0.003"), 0);
  EXPECT_DOUBLE_EQ(noisy.world_overrides.pixel_noise.value(), 0.003);
  EXPECT_EQ(noisy.world_overrides.max_steps.value(), 400u);
  const auto large = MakeTrialSpec(config, ArmNamed(config, "full/large-450x300"), 0);
  EXPECT_EQ(large.world_overrides.width.value(), 450u);
  EXPECT_EQ(large.world_overrides.height.value(), 300u);
  EXPECT_FALSE(large.world_overrides.pixel_noise.has_value());
  const auto clean = MakeTrialSpec(config, ArmNamed(config, "full/clean"), 0);
  EXPECT_FALSE(clean.world_overrides.pixel_noise.has_value());
  EXPECT_FALSE(clean.world_overrides.width.has_value());
  EXPECT_TRUE(MakeTrialSpec(config, ArmNamed(config, "full/random-x"), 0)
                  .world_overrides.random_x_direction.value());
  EXPECT_DOUBLE_EQ(
      MakeTrialSpec(config, ArmNamed(config, "loi/english-0.5"), 0).world_overrides.english.value(),
      0.5);
}

// The plain overrides of a trial reach the wire whole: every field of pong.v1.WorldConfig
// has an override of the same name, ToProto sets exactly the overridden fields, and the
// manifest writes them as protobuf's JSON of the wire message would. The one exception is the
// scheduled changes (`changes`), which no experiment sets: a world that changes is created by
// the tests and tools that study it, not through a trial's overrides.
TEST(WorldOverrides, EveryWorldConfigFieldIsOverriddenAndReachesTheWire) {
  runtime::WorldOverrides all;
  std::set<std::string> names;
  runtime::ForEachWorldOverride([&](const char* name, auto member) {
    names.insert(name);
    using Value = typename std::remove_reference_t<decltype(all.*member)>::value_type;
    if constexpr (std::is_same_v<Value, bool>) {
      all.*member = true;
    } else if constexpr (std::is_integral_v<Value>) {
      all.*member = static_cast<Value>(names.size() + 100);
    } else {
      all.*member = 0.125 * static_cast<double>(names.size());
    }
  });
  const auto* descriptor = pong::v1::WorldConfig::descriptor();
  ASSERT_NE(descriptor->FindFieldByName("changes"), nullptr);
  ASSERT_EQ(names.size() + 1, static_cast<size_t>(descriptor->field_count()));
  const pong::v1::WorldConfig wire = runtime::ToProto(all);
  const auto* reflection = pong::v1::WorldConfig::GetReflection();
  for (int i = 0; i < descriptor->field_count(); ++i) {
    const auto* field = descriptor->field(i);
    if (field->name() == "changes") continue;
    EXPECT_TRUE(names.contains(field->name())) << field->name();
    EXPECT_TRUE(reflection->HasField(wire, field)) << field->name();
  }
  EXPECT_EQ(runtime::ToProto(runtime::WorldOverrides{}).ByteSizeLong(), 0u);

  ExperimentConfig config = DefaultConfig(ExperimentKind::kFig5);
  config.world_overrides = all;
  std::string json;
  google::protobuf::util::JsonPrintOptions options;
  options.preserve_proto_field_names = true;
  ASSERT_TRUE(google::protobuf::util::MessageToJsonString(wire, &json, options).ok());
  EXPECT_EQ(ManifestJson(config)["world_overrides"], nlohmann::json::parse(json));
  auto back = ConfigFromManifest(ManifestJson(config));
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_EQ(back->world_overrides, all);
}

TEST(Settings, EveryArmOfATrialMeetsTheSameSeeds) {
  for (const auto kind : {ExperimentKind::kRefinementReadings, ExperimentKind::kRobustness}) {
    ExperimentConfig config = DefaultConfig(kind);
    config.seed = 7;
    std::set<uint64_t> world_seeds;
    for (int k = 0; k < 5; ++k) {
      const auto first = MakeTrialSpec(config, config.arms.front(), k);
      world_seeds.insert(first.world_seed);
      for (const Arm& arm : config.arms) {
        const auto spec = MakeTrialSpec(config, arm, k);
        EXPECT_EQ(spec.world_seed, first.world_seed) << arm.name;
        EXPECT_EQ(spec.agent_seed, first.agent_seed) << arm.name;
      }
      // The same seeds as fig5's trial k: the default reading's arms are fig5's agents.
      const auto fig5 = MakeTrialSpec(config, DefaultArms(ExperimentKind::kFig5)[2], k);
      EXPECT_EQ(fig5.world_seed, first.world_seed);
    }
    EXPECT_EQ(world_seeds.size(), 5u);
  }
}

TEST(Settings, TheManifestRecordsEachArmsReadingAndWorld) {
  for (const auto kind : {ExperimentKind::kRefinementReadings, ExperimentKind::kRobustness}) {
    const ExperimentConfig config = DefaultConfig(kind);
    const nlohmann::json manifest = ManifestJson(config);
    auto parsed = ConfigFromManifest(manifest);
    ASSERT_TRUE(parsed.ok()) << parsed.status().message();
    EXPECT_EQ(parsed->arms, config.arms);
    EXPECT_EQ(ManifestJson(*parsed), manifest);
  }
  const nlohmann::json readings = ManifestJson(DefaultConfig(ExperimentKind::kRefinementReadings));
  for (const auto& arm : readings["agents"]) {
    if (arm["name"] == "loo/loo-full") {
      EXPECT_EQ(arm["setting"], "loo-full");
      EXPECT_EQ(arm["refinement"]["leave_one_out_baseline"], "full");
    }
    if (arm["name"] == "loi/default") {
      EXPECT_FALSE(arm.contains("refinement"));
    }
  }
  const nlohmann::json robustness = ManifestJson(DefaultConfig(ExperimentKind::kRobustness));
  for (const auto& arm : robustness["agents"]) {
    if (arm["name"] == "loi/noise-0.01") {
      EXPECT_DOUBLE_EQ(arm["world_overrides"]["pixel_noise"].get<double>(), 0.01);
    }
  }
  // The paper's figures keep their manifests: name, kind and variable per arm.
  const nlohmann::json fig5 = ManifestJson(DefaultConfig(ExperimentKind::kFig5));
  for (const auto& arm : fig5["agents"]) {
    EXPECT_EQ(arm.size(), 3u) << arm.dump();
  }
}

TEST(Settings, ResumingWithAnotherReadingIsRefused) {
  const fs::path root = TempRoot("resume");
  ExperimentConfig config = DefaultConfig(ExperimentKind::kRefinementReadings);
  config.trials = 2;
  config.episodes = 4;
  ASSERT_TRUE(RunExperiment(config, root, ReadingWorkers(), Quiet()).ok());
  ExperimentConfig other = config;
  for (Arm& arm : other.arms) {
    if (arm.name == "loi/redundant-0.95") arm.refinement.redundancy_share = 0.9;
  }
  auto refused = RunExperiment(other, root, ReadingWorkers(), Quiet());
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.status().code(), p2p::StatusCode::kFailedPrecondition);
  EXPECT_NE(refused.status().message().find("agents"), std::string::npos);
  ExperimentConfig other_world = DefaultConfig(ExperimentKind::kRobustness);
  other_world.trials = 1;
  other_world.episodes = 2;
  const fs::path world_root = root / "robustness";
  ASSERT_TRUE(RunExperiment(other_world, world_root, ReadingWorkers(), Quiet()).ok());
  other_world.arms.back().world_overrides.width = 460;
  EXPECT_EQ(RunExperiment(other_world, world_root, ReadingWorkers(), Quiet()).status().code(),
            p2p::StatusCode::kFailedPrecondition);
  fs::remove_all(root);
}

TEST(Settings, OneRowPerReadingWithItsComparisons) {
  const fs::path root = TempRoot("rows");
  ExperimentConfig config = DefaultConfig(ExperimentKind::kRefinementReadings);
  config.trials = 3;
  config.episodes = 12;
  auto report = RunExperiment(config, root, ReadingWorkers(), Quiet());
  ASSERT_TRUE(report.ok()) << report.status().message();
  const nlohmann::json rows = SettingRows(config, report->summary);
  ASSERT_EQ(rows.size(), RefinementReadings().size());
  for (const auto& row : rows) {
    const std::string reading = row["setting"].get<std::string>();
    EXPECT_EQ(row["full"]["agent"], "full");
    EXPECT_EQ(row["loo"]["agent"], "loo/" + reading);
    EXPECT_EQ(row["loo"]["manifest"]["setting"], reading);
    EXPECT_EQ(row["loi"]["agent"], reading == "loo-full" ? "loi/default" : "loi/" + reading);
    // loi > loo, loi > full, loo > full, over episodes 3-12 and 1-12.
    ASSERT_EQ(row["comparisons"].size(), 6u) << reading;
    for (const auto& c : row["comparisons"]) EXPECT_TRUE(c["p_one_sided"].is_number());
    EXPECT_EQ(row["loi"]["mean_hits_all_episodes"],
              report->summary["agents"][row["loi"]["agent"].get<std::string>()]
                             ["mean_hits_all_episodes"]);
  }
  // The fake's hits grow with the evaluation episodes: eval-1 scores below the default.
  EXPECT_LT(rows[2]["loi"]["mean_hits_all_episodes"].get<double>(),
            rows[0]["loi"]["mean_hits_all_episodes"].get<double>());
  fs::remove_all(root);
}

TEST(Settings, WilsonIntervalOfAShare) {
  const auto [low, high] = WilsonInterval95(5, 10);
  EXPECT_NEAR(low, 0.2366, 1e-4);
  EXPECT_NEAR(high, 0.7634, 1e-4);
  const auto [none_low, none_high] = WilsonInterval95(0, 50);
  EXPECT_NEAR(none_low, 0, 1e-12);
  EXPECT_NEAR(none_high, 0.0714, 1e-4);
  const auto [all_low, all_high] = WilsonInterval95(50, 50);
  EXPECT_NEAR(all_low, 0.9286, 1e-4);
  EXPECT_NEAR(all_high, 1, 1e-12);
}

TEST(RobustnessEndToEnd, TheSurveyPerceivesWhatTheTrialsPerceivedWholeOrSharded) {
  auto pool = cli::ServerPool::Open({});
  ASSERT_TRUE(pool.ok()) << pool.status().message();
  const fs::path root = TempRoot("e2e");
  ExperimentConfig config = DefaultConfig(ExperimentKind::kRobustness);
  config.trials = 2;
  config.episodes = 2;
  std::vector<Arm> arms;
  for (const Arm& arm : config.arms) {
    if (arm.setting == "noise-0.01" || arm.setting == "small-150x100") arms.push_back(arm);
  }
  config.arms = arms;
  const ConnectFunction connect = [&](int w) {
    auto client = pool->Connect(0, fmt::format("experiment_settings_test survey {}", w));
    if (!client.ok()) return p2p::Result<runtime::ServerFailover>(client.status());
    return p2p::Result<runtime::ServerFailover>(runtime::ServerFailover(std::move(client).value()));
  };
  RunOptions options = Quiet();
  options.jobs = 2;
  auto report = RunExperiment(config, root / "whole", InterleavedWorkers(*pool, 4), options);
  ASSERT_TRUE(report.ok()) << report.status().message();
  ASSERT_TRUE(SurveyPerception(config, root / "whole", connect, 2).ok());
  auto survey = SummarizeSurvey(config, root / "whole");
  ASSERT_TRUE(survey.ok()) << survey.status().message();
  ASSERT_EQ(survey->size(), 2u);
  for (const std::string setting : {"noise-0.01", "small-150x100"}) {
    EXPECT_EQ((*survey)[setting]["trials"], 2);
    EXPECT_EQ((*survey)[setting]["failed"], 0);
  }

  // Each trial's perceived surface variables give exactly the variables its full agent used.
  const auto records = nlohmann::json::parse(Slurp(root / "whole" / "perception.json"));
  ASSERT_EQ(records.size(), 4u);
  const std::string rows = Slurp(root / "whole" / "trials.csv");
  for (const auto& record : records) {
    std::vector<std::string> surface;
    for (const auto& v : record["surface_variables"]) surface.push_back(v.get<std::string>());
    const learning::DerivedVariables derived(surface);
    std::string joined;
    for (const auto& name : derived.names()) {
      if (!joined.empty()) joined += ';';
      joined += name;
    }
    const std::string prefix = fmt::format(
        "\"full/{}\",{},1,", record["setting"].get<std::string>(), record["trial"].get<int>());
    const auto at = rows.find(prefix);
    ASSERT_NE(at, std::string::npos) << prefix;
    const std::string line = rows.substr(at, rows.find('\n', at) - at);
    EXPECT_NE(line.find("\"" + joined + "\""), std::string::npos) << line << " vs " << joined;
  }

  // Surveying again is a no-op; two shards surveyed and copied give the same records.
  const std::string whole = Slurp(root / "whole" / "perception.json");
  ASSERT_TRUE(SurveyPerception(config, root / "whole", connect, 1).ok());
  ASSERT_TRUE(SummarizeSurvey(config, root / "whole").ok());
  EXPECT_EQ(Slurp(root / "whole" / "perception.json"), whole);
  std::vector<fs::path> shards;
  for (int i = 0; i < 2; ++i) {
    ExperimentConfig part = config;
    part.shard = {i, 2};
    shards.push_back(root / fmt::format("shard{}", i));
    ASSERT_TRUE(SurveyPerception(part, shards.back(), connect, 1).ok());
  }
  ASSERT_TRUE(CopySurvey(shards, root / "merged").ok());
  auto merged = SummarizeSurvey(config, root / "merged");
  ASSERT_TRUE(merged.ok()) << merged.status().message();
  EXPECT_EQ(*merged, *survey);
  EXPECT_EQ(Slurp(root / "merged" / "perception.json"), whole);

  const nlohmann::json settings = SettingRows(config, report->summary, *survey);
  ASSERT_EQ(settings.size(), 2u);
  EXPECT_EQ(settings[0]["perception"], (*survey)[settings[0]["setting"].get<std::string>()]);
  EXPECT_DOUBLE_EQ(settings[0]["loi"]["manifest"]["world_overrides"]["pixel_noise"].get<double>(),
                   0.01);
  fs::remove_all(root);
}

}  // namespace
}  // namespace bootstrap::experiment
