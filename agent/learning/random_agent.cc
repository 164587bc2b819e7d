#include "agent/learning/random_agent.h"

namespace bootstrap::learning {

Action RandomAgent::Draw() {
  return ActionFromIndex(static_cast<int>(rng_.UniformInt(kNumActions)));
}

Action RandomAgent::BeginEpisode(std::span<const double>) { return Draw(); }

std::optional<Action> RandomAgent::Step(double, std::span<const double>, EpisodeEnd end) {
  if (end != EpisodeEnd::kContinuing) return std::nullopt;
  return Draw();
}

}  // namespace bootstrap::learning
