// One learning step of the full qualitative agent: derived variables (DERIV, DIFF) of the
// four surface variables, the qualitative features, Q values and the Sarsa(lambda) update.
// Goal: under 2 microseconds. Also the same step for the tile-coding baseline.

#include <vector>

#include <benchmark/benchmark.h>

#include "agent/learning/qualitative_agent.h"
#include "agent/learning/tile_coding_agent.h"
#include "pong/common/rng.h"

namespace bootstrap::learning {
namespace {

// Surface values that wander like the game's: paddles, puck x and y.
std::vector<std::vector<double>> Trajectory(int n) {
  p2p::Rng rng(42);
  std::vector<std::vector<double>> frames;
  double paddle = 100, x = 150, y = 100;
  for (int i = 0; i < n; ++i) {
    paddle += 2.0 * (static_cast<double>(rng.UniformInt(3)) - 1);
    x += rng.Bernoulli(0.5) ? 3 : -3;
    y += rng.Uniform(-0.5, 0.5);
    frames.push_back({paddle, paddle, x, y});
  }
  return frames;
}

void RunSteps(benchmark::State& state, Agent& agent) {
  // Episodes of the step cap's length, so traces live as long as in the game.
  const auto frames = Trajectory(1000);
  agent.BeginEpisode(frames[0]);
  size_t i = 1;
  for (auto _ : state) {
    const double reward = (i % 97 == 0) ? 1.0 : 0.0;
    const bool last = i + 1 == frames.size();
    auto action =
        agent.Step(reward, frames[i], last ? EpisodeEnd::kTruncated : EpisodeEnd::kContinuing);
    benchmark::DoNotOptimize(action);
    if (last) {
      agent.BeginEpisode(frames[0]);
      i = 0;
    }
    ++i;
  }
}

void BM_QualitativeLearningStep(benchmark::State& state) {
  QualitativeAgent agent({"y_l", "y_r", "x_p", "y_p"}, 1);
  RunSteps(state, agent);
}
BENCHMARK(BM_QualitativeLearningStep);

void BM_TileCodingLearningStep(benchmark::State& state) {
  auto agent = TileCodingAgent::Create({"y_l", "y_r", "x_p", "y_p"},
                                       {Variable::Surface("y_p"), Variable::Surface("y_l")}, 1);
  RunSteps(state, **agent);
}
BENCHMARK(BM_TileCodingLearningStep);

}  // namespace
}  // namespace bootstrap::learning

BENCHMARK_MAIN();
