#include "agent/learning/qualitative_agent.h"

#include <utility>

#include "common/check.h"

namespace bootstrap::learning {

QualitativeAgent::QualitativeAgent(std::vector<std::string> surface_names, uint64_t seed,
                                   QualitativeAgentConfig config)
    : derived_(std::move(surface_names)),
      features_(derived_.size(), config.qualitative),
      sarsa_(features_.num_features(), config.sarsa),
      active_(features_.MakeBuffer()),
      rng_(seed) {
  P2P_CHECK(!derived_.surface_names().empty());
}

void QualitativeAgent::Observe(std::span<const double> surface) {
  derived_.Update(surface);
  features_.Compute(derived_.values(), active_);
}

Action QualitativeAgent::BeginEpisode(std::span<const double> surface) {
  derived_.BeginEpisode();
  Observe(surface);
  return learning_ ? sarsa_.BeginEpisode(active_, rng_) : sarsa_.GreedyAction(active_, rng_);
}

std::optional<Action> QualitativeAgent::Step(double reward, std::span<const double> surface,
                                             EpisodeEnd end) {
  Observe(surface);
  if (!learning_) {
    if (end != EpisodeEnd::kContinuing) return std::nullopt;
    return sarsa_.GreedyAction(active_, rng_);
  }
  return sarsa_.Advance(reward, active_, end, rng_);
}

std::vector<std::string> QualitativeAgent::VariablesInUse() const {
  std::vector<std::string> names;
  for (int v = 0; v < derived_.size(); ++v) {
    if (features_.enabled(v)) names.push_back(derived_.names()[static_cast<size_t>(v)]);
  }
  return names;
}

void QualitativeAgent::EnableOnly(std::span<const int> variables) {
  for (int v = 0; v < derived_.size(); ++v) features_.set_enabled(v, false);
  for (int v : variables) features_.set_enabled(v, true);
}

p2p::Status QualitativeAgent::EnableOnly(std::string_view name) {
  const auto index = derived_.Find(name);
  if (!index) {
    std::string known;
    for (const auto& n : derived_.names()) known += (known.empty() ? "" : ", ") + n;
    return p2p::NotFound("no derived variable '" + std::string(name) + "' (known: " + known + ")");
  }
  const int only[] = {*index};
  EnableOnly(only);
  return p2p::Status::Ok();
}

}  // namespace bootstrap::learning
