// Per-frame cost of perception: background subtraction + components + tracking (the whole
// LearnedPerceiver::Observe), the subtraction + components part alone, and the learning
// period's background votes, over frames of babbling play rendered by pong::world after a
// learning period. The median over repetitions is the figure to report:
//   perception_bench --benchmark_repetitions=10 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <vector>

#include "agent/perception/babbler.h"
#include "agent/perception/background_model.h"
#include "agent/perception/components.h"
#include "tests/perception/local_learning.h"

namespace bootstrap::perception {
namespace {

struct Recording {
  test_support::LocalLearning learned;
  std::vector<p2p::BitFrame> frames;
  std::vector<bool> episode_start;
};

// A learning period, then `n` frames of babbling play with episode starts marked.
Recording Record(double pixel_noise, int n) {
  pong::world::WorldConfig wc;
  wc.pixel_noise = pixel_noise;
  Recording r{test_support::LearnLocally(wc, 1), {}, {}};
  pong::world::World& world = r.learned.world;
  p2p::Rng rng(2);
  Babbler babbler(wc.height, 0.125, 0.5);
  world.Reset();
  bool start = true;
  for (int i = 0; i < n; ++i) {
    p2p::BitFrame frame;
    world.Render(frame);
    r.frames.push_back(std::move(frame));
    r.episode_start.push_back(start);
    start = world.episode_over();
    if (start) {
      world.Reset();
      babbler.BeginEpisode();
    } else {
      world.Step(babbler.Next(Babbler::TrackingActions(), rng));
    }
  }
  return r;
}

void BM_PerceiveFrame(benchmark::State& state) {
  static const Recording clean = Record(0.0, 4000);
  static const Recording noisy = Record(0.001, 4000);
  const Recording& r = state.range(0) == 0 ? clean : noisy;
  LearnedPerceiver& p = *r.learned.perceiver;
  size_t i = 0;
  for (auto _ : state) {
    if (r.episode_start[i]) p.BeginEpisode();
    p.Observe(r.frames[i]);
    benchmark::DoNotOptimize(p.surface_values().data());
    if (++i == r.frames.size()) i = 0;
  }
  state.SetLabel(state.range(0) == 0 ? "default world" : "pixel_noise 0.001");
}
BENCHMARK(BM_PerceiveFrame)->Arg(0)->Arg(1);

// Arg: frames cycled over; 4000 (30 MB) come from memory, 16 from the cache, as a frame that
// was just decoded does on the agent's step path.
void BM_SubtractAndLabel(benchmark::State& state) {
  static const Recording clean = Record(0.0, 4000);
  const p2p::BitFrame& background = clean.learned.perceiver->background();
  const auto frames = static_cast<size_t>(state.range(0));
  ComponentLabeler labeler;
  size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(labeler.Label(clean.frames[i], background).data());
    if (++i == frames) i = 0;
  }
}
BENCHMARK(BM_SubtractAndLabel)->Arg(4000)->Arg(16);

// The background votes of the learning period (BackgroundModel::Observe) over frames of
// babbling play, clean (Arg 0) and with pixel noise (Arg 1).
void BM_BackgroundVote(benchmark::State& state) {
  static const Recording clean = Record(0.0, 4000);
  static const Recording noisy = Record(0.001, 4000);
  const Recording& r = state.range(0) == 0 ? clean : noisy;
  const p2p::BitFrame& first = r.frames.front();
  BackgroundModel model(first.width(), first.height(), 8);
  size_t i = 0;
  for (auto _ : state) {
    model.Observe(r.frames[i]);
    if (++i == r.frames.size()) i = 0;
  }
  benchmark::DoNotOptimize(model.frames());
  state.SetLabel(state.range(0) == 0 ? "default world" : "pixel_noise 0.001");
}
BENCHMARK(BM_BackgroundVote)->Arg(0)->Arg(1);

}  // namespace
}  // namespace bootstrap::perception

BENCHMARK_MAIN();
