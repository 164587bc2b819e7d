#include "agent/learning/qualitative_agent.h"

namespace bootstrap::learning {

namespace {

int NumDerived(const std::vector<std::string>& surface_names) {
  return DerivedVariables(surface_names).size();
}

}  // namespace

QualitativeAgent::QualitativeAgent(const std::vector<std::string>& surface_names, uint64_t seed,
                                   QualitativeAgentConfig config)
    : LinearSarsaAgent(surface_names, kNumQuals * NumDerived(surface_names),
                       NumDerived(surface_names), config.sarsa, seed),
      features_(derived().size(), config.qualitative) {}

void QualitativeAgent::ComputeFeatures(std::span<const double> /*surface*/,
                                       ActiveFeatures& active) {
  features_.Compute(derived().values(), active);
}

std::vector<std::string> QualitativeAgent::VariablesInUse() const {
  std::vector<std::string> names;
  for (int v = 0; v < derived().size(); ++v) {
    if (features_.enabled(v)) names.push_back(derived().names()[static_cast<size_t>(v)]);
  }
  return names;
}

void QualitativeAgent::EnableOnly(std::span<const int> variables) {
  for (int v = 0; v < derived().size(); ++v) features_.set_enabled(v, false);
  for (int v : variables) features_.set_enabled(v, true);
}

p2p::Status QualitativeAgent::EnableOnly(const Variable& variable) {
  const auto index = derived().Find(variable);
  if (!index) {
    std::string known;
    for (const auto& n : derived().names()) known += (known.empty() ? "" : ", ") + n;
    return p2p::NotFound("no derived variable '" + variable.Name() + "' (known: " + known + ")");
  }
  const int only[] = {*index};
  EnableOnly(only);
  return p2p::Status::Ok();
}

}  // namespace bootstrap::learning
