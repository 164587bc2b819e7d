#include "agent/runtime/agent_factory.h"

#include "agent/learning/qualitative_agent.h"
#include "agent/learning/random_agent.h"
#include "agent/learning/tile_coding_agent.h"

namespace bootstrap::runtime {
namespace {

p2p::Result<std::unique_ptr<learning::Agent>> Qualitative(
    const std::vector<std::string>& surface_names, uint64_t seed, const std::string* only) {
  if (surface_names.empty()) {
    return p2p::FailedPrecondition("perception found no surface variables to learn over");
  }
  auto agent = std::make_unique<learning::QualitativeAgent>(surface_names, seed);
  if (only) {
    if (auto s = agent->EnableOnly(*only); !s.ok()) return s;
  }
  return std::unique_ptr<learning::Agent>(std::move(agent));
}

p2p::Result<std::unique_ptr<learning::Agent>> Tiles(const std::vector<std::string>& surface_names,
                                                    std::vector<std::string> inputs,
                                                    uint64_t seed) {
  auto agent = learning::TileCodingAgent::Create(surface_names, std::move(inputs), seed);
  if (!agent.ok()) return agent.status();
  return std::unique_ptr<learning::Agent>(std::move(agent).value());
}

}  // namespace

p2p::Result<std::unique_ptr<learning::Agent>> MakeAgent(
    AgentKind kind, const std::vector<std::string>& surface_names, uint64_t seed,
    const std::string& variable) {
  switch (kind) {
    case AgentKind::kRandom:
      return std::unique_ptr<learning::Agent>(std::make_unique<learning::RandomAgent>(seed));
    case AgentKind::kFull:
    case AgentKind::kLeaveOneIn:
    case AgentKind::kLeaveOneOut:
      return Qualitative(surface_names, seed, nullptr);
    case AgentKind::kQualDerived: {
      const std::string name = kPaddleMinusPuck;
      return Qualitative(surface_names, seed, &name);
    }
    case AgentKind::kTileDerived:
      return Tiles(surface_names, {kPaddleMinusPuck}, seed);
    case AgentKind::kTileSurface:
      return Tiles(surface_names, {kPuckY, kPaddleY}, seed);
    case AgentKind::kSingleVariable:
      if (variable.empty()) {
        return p2p::InvalidArgument("the single-variable agent needs a variable name");
      }
      return Qualitative(surface_names, seed, &variable);
  }
  return p2p::InvalidArgument("unknown agent kind");
}

}  // namespace bootstrap::runtime
