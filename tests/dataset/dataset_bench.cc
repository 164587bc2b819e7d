// The cost of recording (docs/DATASETS.md, "Cost"): DatasetWriter's time per step of 1,000-step
// episodes of 300 x 200 Pong-like frames (walls, two paddles, a moving puck), the episode's
// write (unpack, gzip, flush, metadata.json) included, and the bytes each episode adds to the
// file, for both observation formats and two gzip levels.

#include <benchmark/benchmark.h>

#include <filesystem>
#include <string>
#include <vector>

#include <unistd.h>

#include "dataset/dataset_writer.h"

namespace {

namespace fs = std::filesystem;

constexpr int kSteps = 1000;

std::vector<p2p::BitFrame> PongFrames() {
  std::vector<p2p::BitFrame> frames;
  for (int t = 0; t <= kSteps; ++t) {
    p2p::BitFrame f(300, 200);
    for (int y : {0, 1, 198, 199}) f.SetRowSpan(y, 0, 299);
    const int paddle = 85 + (t / 7) % 60 - 30;
    for (int y = paddle; y < paddle + 30; ++y) {
      f.SetRowSpan(y, 10, 13);
      f.SetRowSpan(y, 286, 289);
    }
    const int x = 20 + (3 * t) % 260;
    const int y = 10 + t % 180;
    for (int dy = 0; dy < 4; ++dy) f.SetRowSpan(y + dy, x, x + 3);
    frames.push_back(std::move(f));
  }
  return frames;
}

void BM_RecordEpisode(benchmark::State& state) {
  const auto format = state.range(0) == 0 ? pong::dataset::ObservationFormat::kPixels
                                          : pong::dataset::ObservationFormat::kPacked;
  const auto frames = PongFrames();
  const fs::path root = fs::temp_directory_path() / ("dataset_bench_" + std::to_string(getpid()) +
                                                     "_" + std::to_string(state.range(0)));
  fs::remove_all(root);
  pong::dataset::DatasetInfo info;
  info.dataset_id = "pong/bench-v0";
  info.observations = format;
  info.gzip_level = static_cast<int>(state.range(1));
  auto writer = pong::dataset::DatasetWriter::Create(root.string(), info);
  if (!writer.ok()) {
    state.SkipWithError(writer.status().message().c_str());
    return;
  }
  const pong::dataset::EpisodeOrigin origin{.world_key = "bench"};
  int64_t episodes = 0;
  for (auto _ : state) {
    (void)(*writer)->BeginEpisode(origin, std::nullopt, 1, frames[0]);
    for (int t = 1; t <= kSteps; ++t) {
      (*writer)->AddStep(t % 3, frames[static_cast<size_t>(t)], 0, false, t == kSteps,
                         static_cast<uint32_t>(t));
    }
    if (auto s = (*writer)->EndEpisode(); !s.ok()) {
      state.SkipWithError(s.message().c_str());
      break;
    }
    ++episodes;
  }
  const std::string file = (*writer)->directory() + "/data/main_data.hdf5";
  writer->reset();
  state.SetItemsProcessed(state.iterations() * kSteps);
  if (episodes > 0) {
    state.counters["bytes_per_episode"] =
        static_cast<double>(fs::file_size(file)) / static_cast<double>(episodes);
  }
  state.SetLabel(
      std::string(format == pong::dataset::ObservationFormat::kPixels ? "pixels" : "packed") +
      " gzip " + std::to_string(state.range(1)));
  fs::remove_all(root);
}
// {format (0 = pixels, 1 = packed), gzip level}: the default level 4, and 1.
BENCHMARK(BM_RecordEpisode)
    ->Args({0, 4})
    ->Args({0, 1})
    ->Args({1, 4})
    ->Args({1, 1})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(2.0);

}  // namespace

BENCHMARK_MAIN();
