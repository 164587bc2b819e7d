#include "agent/learning/linear_sarsa_agent.h"

#include <utility>

#include "pong/common/check.h"

namespace bootstrap::learning {

LinearSarsaAgent::LinearSarsaAgent(std::vector<std::string> surface_names, int num_features,
                                   int max_active, const SarsaConfig& sarsa, uint64_t seed)
    : derived_(std::move(surface_names)),
      sarsa_(num_features, sarsa),
      active_(max_active),
      rng_(seed) {
  P2P_CHECK(!derived_.surface_names().empty());
}

void LinearSarsaAgent::Observe(std::span<const double> surface) {
  derived_.Update(surface);
  ComputeFeatures(surface, active_);
}

Action LinearSarsaAgent::BeginEpisode(std::span<const double> surface) {
  derived_.BeginEpisode();
  Observe(surface);
  return learning_ ? sarsa_.BeginEpisode(active_, rng_) : sarsa_.GreedyAction(active_, rng_);
}

std::optional<Action> LinearSarsaAgent::Step(double reward, std::span<const double> surface,
                                             EpisodeEnd end) {
  Observe(surface);
  if (!learning_) {
    if (end != EpisodeEnd::kContinuing) return std::nullopt;
    return sarsa_.GreedyAction(active_, rng_);
  }
  return sarsa_.Advance(reward, active_, end, rng_);
}

}  // namespace bootstrap::learning
