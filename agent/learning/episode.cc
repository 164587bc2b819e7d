#include "agent/learning/episode.h"

namespace bootstrap::learning {

p2p::Result<EpisodeStats> RunEpisode(Environment& env, Agent& agent, std::optional<uint64_t> seed) {
  if (auto s = env.Reset(seed); !s.ok()) return s;
  EpisodeStats stats;
  std::optional<Action> action = agent.BeginEpisode(env.surface_values());
  while (action) {
    if (auto s = env.Step(*action); !s.ok()) return s;
    ++stats.steps;
    const double r = env.reward();
    stats.episode_return += r;
    if (r > 0) ++stats.hits;
    stats.reached_cap = env.end() == EpisodeEnd::kTruncated;
    action = agent.Step(r, env.surface_values(), env.end());
  }
  return stats;
}

}  // namespace bootstrap::learning
