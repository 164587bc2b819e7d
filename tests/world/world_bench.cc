// Step+Render cost per step of the default world, with and without pixel noise.
// Run: world_bench --benchmark_repetitions=10 --benchmark_report_aggregates_only=true
// and read the median.

#include <benchmark/benchmark.h>

#include <cstdint>
#include <utility>

#include "pong/common/bit_frame.h"
#include "pong/common/rng.h"
#include "server/world/world.h"
#include "server/world/world_config.h"

namespace pong::world {
namespace {

World MakeWorld(double pixel_noise) {
  WorldConfig config;
  config.pixel_noise = pixel_noise;
  return std::move(World::Create(config, 42)).value();
}

// One iteration = one agent step: Step (or Reset when the episode is over) then Render into
// the world's own frame, as the server does. The random action is drawn inside the loop; one
// Rng draw costs a few ns.
void StepAndRender(benchmark::State& bench, double pixel_noise) {
  World world = MakeWorld(pixel_noise);
  world.Reset();
  p2p::Rng actions(7);
  world.Render();
  for (auto _ : bench) {
    if (world.episode_over()) {
      world.Reset();
    } else {
      world.Step(static_cast<Action>(actions.UniformInt(kNumActions)));
    }
    benchmark::DoNotOptimize(world.Render().bytes().data());
    benchmark::ClobberMemory();
  }
  bench.SetItemsProcessed(bench.iterations());
}

void BM_StepRender(benchmark::State& bench) { StepAndRender(bench, 0.0); }
void BM_StepRenderNoise001(benchmark::State& bench) { StepAndRender(bench, 0.001); }
void BM_StepRenderNoise05(benchmark::State& bench) { StepAndRender(bench, 0.05); }

// Step alone, for comparison with the render cost.
void BM_StepOnly(benchmark::State& bench) {
  World world = MakeWorld(0.0);
  world.Reset();
  p2p::Rng actions(7);
  for (auto _ : bench) {
    if (world.episode_over()) {
      world.Reset();
    } else {
      benchmark::DoNotOptimize(world.Step(static_cast<Action>(actions.UniformInt(kNumActions))));
    }
  }
  bench.SetItemsProcessed(bench.iterations());
}

BENCHMARK(BM_StepRender);
BENCHMARK(BM_StepRenderNoise001);
BENCHMARK(BM_StepRenderNoise05);
BENCHMARK(BM_StepOnly);

}  // namespace
}  // namespace pong::world

BENCHMARK_MAIN();
