#include "agent/runtime/agent_factory.h"

#include "agent/learning/landmark_agent.h"
#include "agent/learning/qualitative_agent.h"
#include "agent/learning/random_agent.h"
#include "agent/learning/tile_coding_agent.h"

namespace bootstrap::runtime {
namespace {

p2p::Result<std::unique_ptr<learning::Agent>> Qualitative(
    const std::vector<std::string>& surface_names, uint64_t seed, const learning::Variable* only) {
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
                                                    const std::vector<learning::Variable>& inputs,
                                                    uint64_t seed) {
  auto agent = learning::TileCodingAgent::Create(surface_names, inputs, seed);
  if (!agent.ok()) return agent.status();
  return std::unique_ptr<learning::Agent>(std::move(agent).value());
}

}  // namespace

learning::Variable PaddleMinusPuck() { return learning::Variable::Diff("y_l", "y_p"); }
learning::Variable PuckY() { return learning::Variable::Surface("y_p"); }
learning::Variable PaddleY() { return learning::Variable::Surface("y_l"); }

p2p::Result<std::unique_ptr<learning::Agent>> MakeAgent(
    AgentKind kind, const std::vector<std::string>& surface_names, uint64_t seed,
    const std::optional<learning::Variable>& variable) {
  switch (kind) {
    case AgentKind::kRandom:
      return std::unique_ptr<learning::Agent>(std::make_unique<learning::RandomAgent>(seed));
    case AgentKind::kFull:
    case AgentKind::kLeaveOneIn:
    case AgentKind::kLeaveOneOut:
    case AgentKind::kIterating:
    case AgentKind::kScratch:
    case AgentKind::kTruth:
      return Qualitative(surface_names, seed, nullptr);
    case AgentKind::kQualDerived: {
      const learning::Variable only = PaddleMinusPuck();
      return Qualitative(surface_names, seed, &only);
    }
    case AgentKind::kTileDerived:
      return Tiles(surface_names, {PaddleMinusPuck()}, seed);
    case AgentKind::kTileSurface:
      return Tiles(surface_names, {PuckY(), PaddleY()}, seed);
    case AgentKind::kSingleVariable:
      if (!variable) return p2p::InvalidArgument("the single-variable agent needs a variable");
      return Qualitative(surface_names, seed, &*variable);
    case AgentKind::kLandmarks:
      if (surface_names.empty()) {
        return p2p::FailedPrecondition("perception found no surface variables to learn over");
      }
      return std::unique_ptr<learning::Agent>(
          std::make_unique<learning::LandmarkAgent>(surface_names, seed));
  }
  return p2p::InvalidArgument("unknown agent kind");
}

}  // namespace bootstrap::runtime
