#include "agent/experiment/experiment_config.h"

#include <charconv>
#include <limits>
#include <set>
#include <type_traits>
#include <utility>

#include <fmt/format.h>

#include "agent/experiment/ground_truth_perceiver.h"
#include "pong/common/rng.h"

namespace bootstrap::experiment {
namespace {

using runtime::AgentKind;

// The manifest's kinds are the agents' names (runtime::kAgentKindNames, never renamed).
p2p::Result<AgentKind> KindFromTag(const std::string& tag) {
  auto kind = runtime::ParseAgentKind(tag);
  if (!kind.ok()) {
    return p2p::Status(p2p::StatusCode::kDataLoss, fmt::format("unknown agent kind '{}'", tag));
  }
  return kind;
}

// The manifest's names of the leave-one-out baselines, fixed here: never renamed.
std::string BaselineTag(learning::LeaveOneOutBaseline baseline) {
  return baseline == learning::LeaveOneOutBaseline::kFull ? "full" : "refined";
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

// The set fields of `overrides` by their pong.v1.WorldConfig names, as the manifest holds them.
nlohmann::json WorldOverridesJson(const runtime::WorldOverrides& overrides) {
  nlohmann::json json = nlohmann::json::object();
  runtime::ForEachWorldOverride([&](const char* name, auto member) {
    if (overrides.*member) json[name] = *(overrides.*member);
  });
  return json;
}

// Reads WorldOverridesJson's form into `out`; false for what is not an object of known fields
// of the right types (unsigned integers, numbers, booleans).
bool ParseWorldOverrides(const nlohmann::json& json, runtime::WorldOverrides& out) {
  if (!json.is_object()) return false;
  size_t known = 0;
  bool ok = true;
  runtime::ForEachWorldOverride([&](const char* name, auto member) {
    const auto it = json.find(name);
    if (it == json.end()) return;
    ++known;
    using Value = typename std::remove_reference_t<decltype(out.*member)>::value_type;
    if constexpr (std::is_same_v<Value, bool>) {
      ok = ok && it->is_boolean();
    } else if constexpr (std::is_integral_v<Value>) {
      ok = ok && it->is_number_unsigned() &&
           it->template get<uint64_t>() <= std::numeric_limits<Value>::max();
    } else {
      ok = ok && it->is_number();
    }
    if (ok) out.*member = it->template get<Value>();
  });
  return ok && known == json.size();
}

// A scheduled change as the manifest holds it: its episode and kind, with the kind's fields.
nlohmann::json ChangeJson(const pong::v1::ScheduledChange& c) {
  nlohmann::json json = {{"episode", c.episode()}};
  switch (c.change_case()) {
    case pong::v1::ScheduledChange::kSecondPuck:
      json["kind"] = "second_puck";
      break;
    case pong::v1::ScheduledChange::kObstacle:
      json["kind"] = "obstacle";
      json["x"] = c.obstacle().x();
      json["y"] = c.obstacle().y();
      json["width"] = c.obstacle().width();
      json["height"] = c.obstacle().height();
      break;
    case pong::v1::ScheduledChange::kPaddleHeight:
      json["kind"] = "paddle_height";
      json["paddle_height"] = c.paddle_height();
      break;
    case pong::v1::ScheduledChange::CHANGE_NOT_SET:
      json["kind"] = "";
      break;
  }
  return json;
}

// The inverse of ChangeJson; throws nlohmann::json::exception on a missing field.
p2p::Result<pong::v1::ScheduledChange> ChangeFromJson(const nlohmann::json& json) {
  pong::v1::ScheduledChange c;
  c.set_episode(json.at("episode").get<uint32_t>());
  const auto kind = json.at("kind").get<std::string>();
  if (kind == "second_puck") {
    c.mutable_second_puck();
  } else if (kind == "obstacle") {
    c.mutable_obstacle()->set_x(json.at("x").get<uint32_t>());
    c.mutable_obstacle()->set_y(json.at("y").get<uint32_t>());
    c.mutable_obstacle()->set_width(json.at("width").get<uint32_t>());
    c.mutable_obstacle()->set_height(json.at("height").get<uint32_t>());
  } else if (kind == "paddle_height") {
    c.set_paddle_height(json.at("paddle_height").get<uint32_t>());
  } else {
    return p2p::Status(p2p::StatusCode::kDataLoss, fmt::format("unknown change kind '{}'", kind));
  }
  return c;
}

runtime::WorldOverrides NoiseWorld(double noise) {
  runtime::WorldOverrides o;
  o.pixel_noise = noise;
  return o;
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
    case ExperimentKind::kLandmarks:
      return "landmarks";
    case ExperimentKind::kIteration:
      return "iteration";
  }
  P2P_CHECK_MSG(false, "unknown ExperimentKind");
  return "";
}

p2p::Result<ExperimentKind> ParseExperimentKind(const std::string& name) {
  for (auto kind : {ExperimentKind::kFig5, ExperimentKind::kFig6Loi, ExperimentKind::kFig6Tiles,
                    ExperimentKind::kRefinementReadings, ExperimentKind::kRobustness,
                    ExperimentKind::kLandmarks, ExperimentKind::kIteration}) {
    if (ExperimentKindName(kind) == name) return kind;
  }
  return p2p::InvalidArgument(fmt::format(
      "unknown experiment '{}': expected fig5, fig6-loi, fig6-tiles, refinement-readings, "
      "robustness, landmarks or iteration",
      name));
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
  runtime::WorldOverrides english;
  english.english = 0.5;
  variants.push_back(
      {"english-0.5", "english 0.5: a hit changes vy by 0.5 x the hit offset", english});
  runtime::WorldOverrides random_x;
  random_x.random_x_direction = true;
  variants.push_back({"random-x", "the puck starts leftwards or rightwards at random", random_x});
  runtime::WorldOverrides small;
  small.width = 150;
  small.height = 100;
  variants.push_back({"small-150x100", "a 150 x 100 field (half the default's sides)", small});
  runtime::WorldOverrides large;
  large.width = 450;
  large.height = 300;
  variants.push_back({"large-450x300", "a 450 x 300 field (1.5 times the default's sides)", large});
  runtime::WorldOverrides larger;
  larger.width = 600;
  larger.height = 400;
  variants.push_back({"large-600x400", "a 600 x 400 field (twice the default's sides)", larger});
  runtime::WorldOverrides short_paddles;
  short_paddles.paddle_height = 15;
  variants.push_back(
      {"paddles-15", "paddles of 15 rows (half the default's height)", short_paddles});
  runtime::WorldOverrides tall_paddles;
  tall_paddles.paddle_height = 60;
  variants.push_back(
      {"paddles-60", "paddles of 60 rows (twice the default's height)", tall_paddles});
  return variants;
}

std::vector<WorldVariant> LandmarkWorlds() {
  runtime::WorldOverrides band;
  band.centre_band = 0.5;
  return {{"default", "the default world: every hit scores", {}},
          {"centre-band-0.5",
           "a hit scores only off the paddles' centre band: |hit offset| >= 0.5, the centres 7.5 "
           "px apart or more",
           band}};
}

std::vector<WorldChange> WorldChanges() {
  std::vector<WorldChange> changes;
  pong::v1::ScheduledChange puck;
  puck.set_episode(kIterationChangeEpisode);
  puck.mutable_second_puck();
  changes.push_back({"second-puck", "a second puck enters, launched opposite the first", puck});
  pong::v1::ScheduledChange obstacle;
  obstacle.set_episode(kIterationChangeEpisode);
  obstacle.mutable_obstacle()->set_x(200);
  obstacle.mutable_obstacle()->set_y(80);
  obstacle.mutable_obstacle()->set_width(10);
  obstacle.mutable_obstacle()->set_height(40);
  changes.push_back(
      {"obstacle", "a static 10 x 40 block at x 200, y 80 that the puck bounces off", obstacle});
  pong::v1::ScheduledChange paddles;
  paddles.set_episode(kIterationChangeEpisode);
  paddles.set_paddle_height(50);
  changes.push_back({"paddles-50", "both paddles become 50 rows tall (from 30)", paddles});
  return changes;
}

std::vector<std::pair<std::string, AgentKind>> IterationRoles() {
  return {{"iterating", AgentKind::kIterating},
          {"one-shot", AgentKind::kLeaveOneIn},
          {"scratch", AgentKind::kScratch},
          {"truth", AgentKind::kTruth}};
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
    if (arm.change &&
        (arm.change->episode() < 1 || static_cast<int>(arm.change->episode()) > episodes)) {
      return p2p::InvalidArgument(
          fmt::format("agent '{}': its world changes at episode {}, outside the trials' 1 to {} "
                      "(give --episodes {} or more)",
                      arm.name, arm.change->episode(), episodes, arm.change->episode()));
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
    case ExperimentKind::kLandmarks:
    case ExperimentKind::kIteration:
      return 50;
  }
  return 0;
}

int DefaultEpisodes(ExperimentKind kind) {
  switch (kind) {
    case ExperimentKind::kFig5:
    case ExperimentKind::kRefinementReadings:
    case ExperimentKind::kRobustness:
    case ExperimentKind::kLandmarks:
      return 30;
    case ExperimentKind::kFig6Loi:
    case ExperimentKind::kIteration:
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
          Arm arm =
              MakeArm(fmt::format("{}/{}", runtime::AgentKindName(method), reading.name), method);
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
          Arm arm =
              MakeArm(fmt::format("{}/{}", runtime::AgentKindName(agent), variant.name), agent);
          arm.setting = variant.name;
          arm.world_overrides = variant.overrides;
          arms.push_back(std::move(arm));
        }
      }
      return arms;
    }
    case ExperimentKind::kLandmarks: {
      std::vector<Arm> arms;
      for (const WorldVariant& world : LandmarkWorlds()) {
        for (const auto& [role, agent] :
             {std::pair{"fixed", AgentKind::kFull}, std::pair{"learned", AgentKind::kLandmarks}}) {
          Arm arm = MakeArm(fmt::format("{}/{}", role, world.name), agent);
          arm.setting = world.name;
          arm.world_overrides = world.overrides;
          arms.push_back(std::move(arm));
        }
      }
      return arms;
    }
    case ExperimentKind::kIteration: {
      std::vector<Arm> arms;
      for (const WorldChange& change : WorldChanges()) {
        for (const auto& [role, agent] : IterationRoles()) {
          Arm arm = MakeArm(fmt::format("{}/{}", role, change.name), agent);
          arm.setting = change.name;
          arm.change = change.change;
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
  spec.change = arm.change;
  if (arm.kind == AgentKind::kTruth) spec.reference_perception = TruthArmPerception();
  return spec;
}

nlohmann::json ManifestJson(const ExperimentConfig& config) {
  nlohmann::json arms = nlohmann::json::array();
  for (const Arm& arm : config.arms) {
    nlohmann::json entry = {{"name", arm.name},
                            {"kind", runtime::AgentKindName(arm.kind)},
                            {"variable", arm.variable ? arm.variable->Name() : ""}};
    if (!arm.setting.empty()) entry["setting"] = arm.setting;
    if (arm.refinement != learning::RefinementConfig{}) {
      entry["refinement"] = RefinementJson(arm.refinement);
    }
    if (!arm.world_overrides.empty()) {
      entry["world_overrides"] = WorldOverridesJson(arm.world_overrides);
    }
    if (arm.change) entry["change"] = ChangeJson(*arm.change);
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
          {"world_overrides", WorldOverridesJson(config.world_overrides)},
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
      if (arm.contains("change")) {
        auto change = ChangeFromJson(arm["change"]);
        if (!change.ok())
          return bad(fmt::format("agent '{}': {}", parsed.name, change.status().message()));
        parsed.change = std::move(change).value();
      }
      if (arm.contains("world_overrides") &&
          !ParseWorldOverrides(arm["world_overrides"], parsed.world_overrides)) {
        return bad(
            fmt::format("agent '{}': world_overrides are not world config fields of "
                        "the right types",
                        parsed.name));
      }
      config.arms.push_back(std::move(parsed));
    }
    if (!ParseWorldOverrides(manifest.at("world_overrides"), config.world_overrides)) {
      return bad("world_overrides are not world config fields of the right types");
    }
    config.world_config = manifest.at("world_config");
    if (auto status = config.Validate(); !status.ok()) return bad(status.message());
    return config;
  } catch (const nlohmann::json::exception& e) {
    return bad(e.what());
  }
}

}  // namespace bootstrap::experiment
