#include "agent/experiment/experiment_config.h"

#include <charconv>
#include <set>
#include <utility>

#include <fmt/format.h>
#include <google/protobuf/util/json_util.h>
#include <google/protobuf/util/message_differencer.h>

#include "pong/common/rng.h"

namespace bootstrap::experiment {
namespace {

using runtime::AgentKind;

// The kind names of the manifest: fixed here (not taken from runtime) so a manifest written
// today parses the same tomorrow.
std::string KindTag(AgentKind kind) {
  switch (kind) {
    case AgentKind::kRandom:
      return "random";
    case AgentKind::kFull:
      return "full";
    case AgentKind::kLeaveOneIn:
      return "loi";
    case AgentKind::kLeaveOneOut:
      return "loo";
    case AgentKind::kQualDerived:
      return "qual-derived";
    case AgentKind::kTileDerived:
      return "tile-derived";
    case AgentKind::kTileSurface:
      return "tile-surface";
    case AgentKind::kSingleVariable:
      return "single";
  }
  P2P_CHECK_MSG(false, "unknown AgentKind");
  return "";
}

p2p::Result<AgentKind> KindFromTag(const std::string& tag) {
  for (auto kind : {AgentKind::kRandom, AgentKind::kFull, AgentKind::kLeaveOneIn,
                    AgentKind::kLeaveOneOut, AgentKind::kQualDerived, AgentKind::kTileDerived,
                    AgentKind::kTileSurface, AgentKind::kSingleVariable}) {
    if (KindTag(kind) == tag) return kind;
  }
  return p2p::Status(p2p::StatusCode::kDataLoss, fmt::format("unknown agent kind '{}'", tag));
}

// The manifest's names of the leave-one-out baselines, fixed here as the kind tags are.
std::string BaselineTag(learning::LeaveOneOutBaseline baseline) {
  return baseline == learning::LeaveOneOutBaseline::kFull ? "full" : "refined";
}

bool SameRefinement(const learning::RefinementConfig& a, const learning::RefinementConfig& b) {
  return a.threshold_hits == b.threshold_hits && a.evaluation_episodes == b.evaluation_episodes &&
         a.leave_one_out_baseline == b.leave_one_out_baseline &&
         a.evaluation_counts_as_episodes == b.evaluation_counts_as_episodes &&
         a.reset_weights == b.reset_weights && a.redundancy_share == b.redundancy_share;
}

nlohmann::json RefinementJson(const learning::RefinementConfig& r) {
  return {{"threshold_hits", r.threshold_hits},
          {"evaluation_episodes", r.evaluation_episodes},
          {"leave_one_out_baseline", BaselineTag(r.leave_one_out_baseline)},
          {"evaluation_counts_as_episodes", r.evaluation_counts_as_episodes},
          {"reset_weights", r.reset_weights},
          {"redundancy_share", r.redundancy_share}};
}

// The inverse of RefinementJson; throws nlohmann::json::exception on a missing field.
p2p::Result<learning::RefinementConfig> RefinementFromJson(const nlohmann::json& json) {
  learning::RefinementConfig r;
  r.threshold_hits = json.at("threshold_hits").get<int>();
  r.evaluation_episodes = json.at("evaluation_episodes").get<int>();
  const auto baseline = json.at("leave_one_out_baseline").get<std::string>();
  if (baseline == BaselineTag(learning::LeaveOneOutBaseline::kFull)) {
    r.leave_one_out_baseline = learning::LeaveOneOutBaseline::kFull;
  } else if (baseline != BaselineTag(learning::LeaveOneOutBaseline::kRefined)) {
    return p2p::Status(p2p::StatusCode::kDataLoss,
                       fmt::format("unknown leave_one_out_baseline '{}'", baseline));
  }
  r.evaluation_counts_as_episodes = json.at("evaluation_counts_as_episodes").get<bool>();
  r.reset_weights = json.at("reset_weights").get<bool>();
  r.redundancy_share = json.at("redundancy_share").get<double>();
  return r;
}

nlohmann::json WorldConfigJson(const pong::v1::WorldConfig& config) {
  std::string text;
  google::protobuf::util::JsonPrintOptions options;
  options.preserve_proto_field_names = true;
  const auto status = google::protobuf::util::MessageToJsonString(config, &text, options);
  P2P_CHECK_MSG(status.ok(), "WorldConfig does not print as JSON");
  return nlohmann::json::parse(text);
}

bool ParseWorldConfig(const nlohmann::json& json, pong::v1::WorldConfig& out) {
  return google::protobuf::util::JsonStringToMessage(json.dump(), &out).ok();
}

pong::v1::WorldConfig NoiseWorld(double noise) {
  pong::v1::WorldConfig c;
  c.set_pixel_noise(noise);
  return c;
}

Arm MakeArm(std::string name, AgentKind kind) {
  Arm arm;
  arm.name = std::move(name);
  arm.kind = kind;
  return arm;
}

bool ParseInt(std::string_view text, int& out) {
  const char* end = text.data() + text.size();
  auto [ptr, ec] = std::from_chars(text.data(), end, out);
  return ec == std::errc() && ptr == end;
}

}  // namespace

std::string ExperimentKindName(ExperimentKind kind) {
  switch (kind) {
    case ExperimentKind::kFig5:
      return "fig5";
    case ExperimentKind::kFig6Loi:
      return "fig6-loi";
    case ExperimentKind::kFig6Tiles:
      return "fig6-tiles";
    case ExperimentKind::kRefinementReadings:
      return "refinement-readings";
    case ExperimentKind::kRobustness:
      return "robustness";
  }
  P2P_CHECK_MSG(false, "unknown ExperimentKind");
  return "";
}

p2p::Result<ExperimentKind> ParseExperimentKind(const std::string& name) {
  for (auto kind : {ExperimentKind::kFig5, ExperimentKind::kFig6Loi, ExperimentKind::kFig6Tiles,
                    ExperimentKind::kRefinementReadings, ExperimentKind::kRobustness}) {
    if (ExperimentKindName(kind) == name) return kind;
  }
  return p2p::InvalidArgument(fmt::format(
      "unknown experiment '{}': expected fig5, fig6-loi, fig6-tiles, refinement-readings or "
      "robustness",
      name));
}

bool operator==(const Arm& a, const Arm& b) {
  return a.name == b.name && a.kind == b.kind && a.variable == b.variable &&
         a.setting == b.setting && SameRefinement(a.refinement, b.refinement) &&
         google::protobuf::util::MessageDifferencer::Equals(a.world_overrides, b.world_overrides);
}

std::vector<RefinementReading> RefinementReadings() {
  std::vector<RefinementReading> readings;
  const auto add = [&](std::string name, std::string description, auto change, bool loi) {
    learning::RefinementConfig r;
    change(r);
    readings.push_back({std::move(name), std::move(description), r, loi});
  };
  add(
      "default",
      "today's: leave-one-out against the refined set, 3 evaluation episodes "
      "per variable, not counted, weights kept",
      [](learning::RefinementConfig&) {}, true);
  add(
      "loo-full", "leave-one-out disables each variable from the full set",
      [](learning::RefinementConfig& r) {
        r.leave_one_out_baseline = learning::LeaveOneOutBaseline::kFull;
      },
      false);
  add(
      "eval-1", "1 evaluation episode per variable",
      [](learning::RefinementConfig& r) { r.evaluation_episodes = 1; }, true);
  add(
      "eval-counted", "the evaluation episodes take places among the plotted episodes",
      [](learning::RefinementConfig& r) { r.evaluation_counts_as_episodes = true; }, true);
  add(
      "reset", "every weight set to 0 after refinement",
      [](learning::RefinementConfig& r) { r.reset_weights = true; }, true);
  // Variables the world makes equal (the paddles move together: y_l - y_p and y_r - y_p,
  // d(y_l) and d(y_r), ...) agree on every step; 0.95 lets perception disagree on up to 5% of
  // the steps and still calls them redundant, while variables that are only correlated (a
  // paddle and the puck) disagree far more often.
  add(
      "redundant-0.95",
      "redundant variables (same qualitative value on >= 95% of the "
      "evaluation steps) dropped after refinement",
      [](learning::RefinementConfig& r) { r.redundancy_share = 0.95; }, true);
  return readings;
}

std::vector<WorldVariant> WorldVariants() {
  std::vector<WorldVariant> variants;
  variants.push_back({"clean", "the default world: no pixel noise, english 0", {}});
  for (const auto& [name, noise] :
       {std::pair{"noise-0.001", 0.001}, std::pair{"noise-0.003", 0.003},
        std::pair{"noise-0.01", 0.01}}) {
    variants.push_back({name,
                        fmt::format("pixel noise {}: each pixel flipped with this "
                                    "probability in every frame",
                                    noise),
                        NoiseWorld(noise)});
  }
  pong::v1::WorldConfig english;
  english.set_english(0.5);
  variants.push_back(
      {"english-0.5", "english 0.5: a hit changes vy by 0.5 x the hit offset", english});
  pong::v1::WorldConfig random_x;
  random_x.set_random_x_direction(true);
  variants.push_back({"random-x", "the puck starts leftwards or rightwards at random", random_x});
  pong::v1::WorldConfig small;
  small.set_width(150);
  small.set_height(100);
  variants.push_back({"small-150x100", "a 150 x 100 field (half the default's sides)", small});
  pong::v1::WorldConfig large;
  large.set_width(450);
  large.set_height(300);
  variants.push_back({"large-450x300", "a 450 x 300 field (1.5 times the default's sides)", large});
  pong::v1::WorldConfig larger;
  larger.set_width(600);
  larger.set_height(400);
  variants.push_back({"large-600x400", "a 600 x 400 field (twice the default's sides)", larger});
  pong::v1::WorldConfig short_paddles;
  short_paddles.set_paddle_height(15);
  variants.push_back(
      {"paddles-15", "paddles of 15 rows (half the default's height)", short_paddles});
  pong::v1::WorldConfig tall_paddles;
  tall_paddles.set_paddle_height(60);
  variants.push_back(
      {"paddles-60", "paddles of 60 rows (twice the default's height)", tall_paddles});
  return variants;
}

std::string Shard::ToString() const { return fmt::format("{}/{}", index, count); }

p2p::Result<Shard> ParseShard(const std::string& text) {
  const auto slash = text.find('/');
  Shard shard;
  if (slash == std::string::npos ||
      !ParseInt(std::string_view(text).substr(0, slash), shard.index) ||
      !ParseInt(std::string_view(text).substr(slash + 1), shard.count) || shard.count < 1 ||
      shard.index < 0 || shard.index >= shard.count) {
    return p2p::InvalidArgument(fmt::format(
        "bad shard '{}': expected i/n with 0 <= i < n, e.g. 0/2 and 1/2 for two machines", text));
  }
  return shard;
}

p2p::Status ExperimentConfig::Validate() const {
  if (trials < 1) return p2p::InvalidArgument(fmt::format("trials must be >= 1, got {}", trials));
  if (episodes < 1) {
    return p2p::InvalidArgument(fmt::format("episodes must be >= 1, got {}", episodes));
  }
  if (arms.empty()) return p2p::InvalidArgument("an experiment needs at least one agent");
  std::set<std::string> names;
  for (const Arm& arm : arms) {
    if (arm.name.empty()) return p2p::InvalidArgument("an agent has an empty name");
    if (arm.name.find_first_of("\"\n\r;") != std::string::npos) {
      return p2p::InvalidArgument(
          fmt::format("agent name '{}' has a quote, ';' or a line break", arm.name));
    }
    if (!names.insert(arm.name).second) {
      return p2p::InvalidArgument(fmt::format("agent name '{}' is used twice", arm.name));
    }
    if ((arm.kind == AgentKind::kSingleVariable) != arm.variable.has_value()) {
      return p2p::InvalidArgument(fmt::format(
          "agent '{}': a variable is given exactly for single-variable agents", arm.name));
    }
    if (auto s = arm.refinement.Validate(); !s.ok()) {
      return p2p::InvalidArgument(fmt::format("agent '{}': {}", arm.name, s.message()));
    }
  }
  if (shard.count < 1 || shard.index < 0 || shard.index >= shard.count) {
    return p2p::InvalidArgument(fmt::format("bad shard {}", shard.ToString()));
  }
  return p2p::Status::Ok();
}

int DefaultTrials(ExperimentKind kind) {
  switch (kind) {
    case ExperimentKind::kFig5:
    case ExperimentKind::kRefinementReadings:
      return 200;
    case ExperimentKind::kFig6Loi:
    case ExperimentKind::kFig6Tiles:
    case ExperimentKind::kRobustness:
      return 50;
  }
  return 0;
}

int DefaultEpisodes(ExperimentKind kind) {
  switch (kind) {
    case ExperimentKind::kFig5:
    case ExperimentKind::kRefinementReadings:
    case ExperimentKind::kRobustness:
      return 30;
    case ExperimentKind::kFig6Loi:
      return 40;
    case ExperimentKind::kFig6Tiles:
      return 10;
  }
  return 0;
}

std::vector<Arm> DefaultArms(ExperimentKind kind,
                             const std::vector<learning::Variable>& variables) {
  switch (kind) {
    case ExperimentKind::kFig5:
      return {MakeArm("random", AgentKind::kRandom), MakeArm("full", AgentKind::kFull),
              MakeArm("loi", AgentKind::kLeaveOneIn), MakeArm("loo", AgentKind::kLeaveOneOut)};
    case ExperimentKind::kFig6Tiles:
      return {MakeArm("qual-derived", AgentKind::kQualDerived),
              MakeArm("tile-derived", AgentKind::kTileDerived),
              MakeArm("tile-surface", AgentKind::kTileSurface)};
    case ExperimentKind::kFig6Loi: {
      std::vector<Arm> arms;
      for (const auto& v : variables) {
        Arm arm = MakeArm(v.Name(), AgentKind::kSingleVariable);
        arm.variable = v;
        arms.push_back(std::move(arm));
      }
      return arms;
    }
    case ExperimentKind::kRefinementReadings: {
      std::vector<Arm> arms = {MakeArm("full", AgentKind::kFull)};
      for (const RefinementReading& reading : RefinementReadings()) {
        for (const auto method : {AgentKind::kLeaveOneIn, AgentKind::kLeaveOneOut}) {
          if (method == AgentKind::kLeaveOneIn && !reading.applies_to_loi) continue;
          Arm arm = MakeArm(fmt::format("{}/{}", KindTag(method), reading.name), method);
          arm.setting = reading.name;
          arm.refinement = reading.refinement;
          arms.push_back(std::move(arm));
        }
      }
      return arms;
    }
    case ExperimentKind::kRobustness: {
      std::vector<Arm> arms;
      for (const WorldVariant& variant : WorldVariants()) {
        for (const auto agent : {AgentKind::kFull, kRobustnessRefiner}) {
          Arm arm = MakeArm(fmt::format("{}/{}", KindTag(agent), variant.name), agent);
          arm.setting = variant.name;
          arm.world_overrides = variant.overrides;
          arms.push_back(std::move(arm));
        }
      }
      return arms;
    }
  }
  return {};
}

ExperimentConfig DefaultConfig(ExperimentKind kind,
                               const std::vector<learning::Variable>& variables) {
  ExperimentConfig config;
  config.kind = kind;
  config.trials = DefaultTrials(kind);
  config.episodes = DefaultEpisodes(kind);
  config.arms = DefaultArms(kind, variables);
  return config;
}

uint64_t TrialWorldSeed(uint64_t root, int trial) {
  return p2p::DeriveSeed(root, "world", static_cast<uint64_t>(trial));
}

uint64_t TrialAgentSeed(uint64_t root, int trial) {
  return p2p::DeriveSeed(root, "agent", static_cast<uint64_t>(trial));
}

runtime::TrialSpec MakeTrialSpec(const ExperimentConfig& config, const Arm& arm, int trial) {
  runtime::TrialSpec spec;
  spec.kind = arm.kind;
  spec.episodes = config.episodes;
  spec.world_seed = TrialWorldSeed(config.seed, trial);
  spec.agent_seed = TrialAgentSeed(config.seed, trial);
  spec.variable = arm.variable;
  spec.world_overrides = config.world_overrides;
  spec.world_overrides.MergeFrom(arm.world_overrides);
  spec.frames = config.frames;
  spec.refinement = arm.refinement;
  return spec;
}

nlohmann::json ManifestJson(const ExperimentConfig& config) {
  nlohmann::json arms = nlohmann::json::array();
  for (const Arm& arm : config.arms) {
    nlohmann::json entry = {{"name", arm.name},
                            {"kind", KindTag(arm.kind)},
                            {"variable", arm.variable ? arm.variable->Name() : ""}};
    if (!arm.setting.empty()) entry["setting"] = arm.setting;
    if (!SameRefinement(arm.refinement, learning::RefinementConfig{})) {
      entry["refinement"] = RefinementJson(arm.refinement);
    }
    if (arm.world_overrides.ByteSizeLong() > 0) {
      entry["world_overrides"] = WorldConfigJson(arm.world_overrides);
    }
    arms.push_back(std::move(entry));
  }
  return {{"experiment", ExperimentKindName(config.kind)},
          {"trials", config.trials},
          {"episodes", config.episodes},
          {"seed", config.seed},
          {"seed_derivation",
           "world_seed = DeriveSeed(seed, \"world\", k), agent_seed = DeriveSeed(seed, "
           "\"agent\", k) for trial k (0-based)"},
          {"agents", arms},
          {"world_overrides", WorldConfigJson(config.world_overrides)},
          {"world_config", config.world_config}};
}

p2p::Result<ExperimentConfig> ConfigFromManifest(const nlohmann::json& manifest) {
  const auto bad = [](const std::string& what) {
    return p2p::Status(p2p::StatusCode::kDataLoss, "experiment manifest: " + what);
  };
  try {
    ExperimentConfig config;
    auto kind = ParseExperimentKind(manifest.at("experiment").get<std::string>());
    if (!kind.ok()) return bad(kind.status().message());
    config.kind = *kind;
    config.trials = manifest.at("trials").get<int>();
    config.episodes = manifest.at("episodes").get<int>();
    config.seed = manifest.at("seed").get<uint64_t>();
    for (const auto& arm : manifest.at("agents")) {
      auto agent_kind = KindFromTag(arm.at("kind").get<std::string>());
      if (!agent_kind.ok()) return bad(agent_kind.status().message());
      Arm parsed = MakeArm(arm.at("name").get<std::string>(), *agent_kind);
      if (const auto text = arm.at("variable").get<std::string>(); !text.empty()) {
        auto variable = learning::ParseVariable(text);
        if (!variable.ok()) return bad(variable.status().message());
        parsed.variable = std::move(variable).value();
      }
      parsed.setting = arm.value("setting", "");
      if (arm.contains("refinement")) {
        auto refinement = RefinementFromJson(arm["refinement"]);
        if (!refinement.ok()) return bad(refinement.status().message());
        parsed.refinement = *refinement;
      }
      if (arm.contains("world_overrides") &&
          !ParseWorldConfig(arm["world_overrides"], parsed.world_overrides)) {
        return bad(fmt::format("agent '{}': world_overrides do not parse as a pong.v1.WorldConfig",
                               parsed.name));
      }
      config.arms.push_back(std::move(parsed));
    }
    if (!ParseWorldConfig(manifest.at("world_overrides"), config.world_overrides)) {
      return bad("world_overrides do not parse as a pong.v1.WorldConfig");
    }
    config.world_config = manifest.at("world_config");
    if (auto status = config.Validate(); !status.ok()) return bad(status.message());
    return config;
  } catch (const nlohmann::json::exception& e) {
    return bad(e.what());
  }
}

}  // namespace bootstrap::experiment
