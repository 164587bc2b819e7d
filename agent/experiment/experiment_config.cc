#include "agent/experiment/experiment_config.h"

#include <charconv>
#include <set>

#include <fmt/format.h>
#include <google/protobuf/util/json_util.h>

#include "common/rng.h"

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
  }
  P2P_CHECK_MSG(false, "unknown ExperimentKind");
  return "";
}

p2p::Result<ExperimentKind> ParseExperimentKind(const std::string& name) {
  for (auto kind : {ExperimentKind::kFig5, ExperimentKind::kFig6Loi, ExperimentKind::kFig6Tiles}) {
    if (ExperimentKindName(kind) == name) return kind;
  }
  return p2p::InvalidArgument(
      fmt::format("unknown experiment '{}': expected fig5, fig6-loi or fig6-tiles", name));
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
  }
  if (shard.count < 1 || shard.index < 0 || shard.index >= shard.count) {
    return p2p::InvalidArgument(fmt::format("bad shard {}", shard.ToString()));
  }
  return p2p::Status::Ok();
}

int DefaultTrials(ExperimentKind kind) {
  switch (kind) {
    case ExperimentKind::kFig5:
      return 200;
    case ExperimentKind::kFig6Loi:
    case ExperimentKind::kFig6Tiles:
      return 50;
  }
  return 0;
}

int DefaultEpisodes(ExperimentKind kind) {
  switch (kind) {
    case ExperimentKind::kFig5:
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
      return {{"random", AgentKind::kRandom, {}},
              {"full", AgentKind::kFull, {}},
              {"loi", AgentKind::kLeaveOneIn, {}},
              {"loo", AgentKind::kLeaveOneOut, {}}};
    case ExperimentKind::kFig6Tiles:
      return {{"qual-derived", AgentKind::kQualDerived, {}},
              {"tile-derived", AgentKind::kTileDerived, {}},
              {"tile-surface", AgentKind::kTileSurface, {}}};
    case ExperimentKind::kFig6Loi: {
      std::vector<Arm> arms;
      for (const auto& v : variables) arms.push_back({v.Name(), AgentKind::kSingleVariable, v});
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
  return spec;
}

nlohmann::json ManifestJson(const ExperimentConfig& config) {
  nlohmann::json arms = nlohmann::json::array();
  for (const Arm& arm : config.arms) {
    arms.push_back({{"name", arm.name},
                    {"kind", KindTag(arm.kind)},
                    {"variable", arm.variable ? arm.variable->Name() : ""}});
  }
  std::string overrides;
  google::protobuf::util::JsonPrintOptions options;
  options.preserve_proto_field_names = true;
  const auto status =
      google::protobuf::util::MessageToJsonString(config.world_overrides, &overrides, options);
  P2P_CHECK_MSG(status.ok(), "WorldConfig does not print as JSON");
  return {{"experiment", ExperimentKindName(config.kind)},
          {"trials", config.trials},
          {"episodes", config.episodes},
          {"seed", config.seed},
          {"seed_derivation",
           "world_seed = DeriveSeed(seed, \"world\", k), agent_seed = DeriveSeed(seed, "
           "\"agent\", k) for trial k (0-based)"},
          {"agents", arms},
          {"world_overrides", nlohmann::json::parse(overrides)},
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
      Arm parsed{arm.at("name").get<std::string>(), *agent_kind, std::nullopt};
      if (const auto text = arm.at("variable").get<std::string>(); !text.empty()) {
        auto variable = learning::ParseVariable(text);
        if (!variable.ok()) return bad(variable.status().message());
        parsed.variable = std::move(variable).value();
      }
      config.arms.push_back(std::move(parsed));
    }
    const auto parsed = google::protobuf::util::JsonStringToMessage(
        manifest.at("world_overrides").dump(), &config.world_overrides);
    if (!parsed.ok()) return bad("world_overrides do not parse as a pong.v1.WorldConfig");
    config.world_config = manifest.at("world_config");
    if (auto status = config.Validate(); !status.ok()) return bad(status.message());
    return config;
  } catch (const nlohmann::json::exception& e) {
    return bad(e.what());
  }
}

}  // namespace bootstrap::experiment
