// pong-record: records the episodes of any world watched on a pong-server's frame stream, as a
// Minari-layout dataset (docs/DATASETS.md), whoever plays it: a spectator, so at no cost to
// the playing client. Each episode is recorded from its reset frame to its end, with the
// actions the stream carries; frames before the first reset are skipped, and an episode with
// a frame missing (a stream that dropped frames under load) is discarded with a warning.
//
// Replayable only with --world-seed (and --world-config when the world was not created with
// the defaults) and from the world's first episode, unless the player reseeded its resets.

#include <fmt/format.h>
#include <google/protobuf/util/json_util.h>
#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>

#include "client/flags/curve_key_flags.h"
#include "dataset/dataset_writer.h"
#include "metrics/json_log.h"
#include "pong/client/observation.h"
#include "pong/client/stream_subscriber.h"

namespace {

using pong::metrics::LineLevel;

void Log(LineLevel level, const std::string& message) {
  pong::metrics::LogLine(level, "pong-record", message);
}

int Fail(const std::string& message) {
  Log(LineLevel::kError, message);
  return 1;
}

struct RecordOptions {
  std::string stream = "tcp://127.0.0.1:5556";
  uint64_t world = 0;
  std::string root;
  std::string dataset_id = "pong/stream-v0";
  std::string observations = "pixels";
  std::string author;
  int episodes = 1;
  std::optional<uint64_t> world_seed;
  std::string world_config = "{}";
  double idle_seconds = 30;
  std::string log_format = "text";
  pong::client::CurveKeyFiles key_files;
};

int Record(const RecordOptions& opts) {
  pong::v1::WorldConfig config;
  if (!google::protobuf::util::JsonStringToMessage(opts.world_config, &config).ok()) {
    return Fail("--world-config '" + opts.world_config +
                "' is not a pong.v1.WorldConfig in JSON, e.g. '{\"max_steps\": 200}'");
  }
  auto format = pong::dataset::ParseObservationFormat(opts.observations);
  if (!format.ok()) return Fail(format.status().message());
  pong::client::ClientOptions client_options{.client_name = "pong-record"};
  if (auto s = pong::client::LoadCurveKeys(opts.key_files, client_options); !s.ok()) {
    return Fail(s.message());
  }
  auto stream = pong::client::StreamSubscriber::Connect(opts.stream, opts.world, client_options);
  if (!stream.ok()) return Fail(stream.status().message());

  const pong::dataset::EpisodeOrigin origin{.world_key = fmt::format("stream-world-{}", opts.world),
                                            .world_seed = opts.world_seed.value_or(0),
                                            .world_config = opts.world_config,
                                            .replayable = opts.world_seed.has_value(),
                                            .unit = 0};
  std::unique_ptr<pong::dataset::DatasetWriter> writer;
  pong::client::Observation obs;
  uint32_t expected_step = 0;
  int recorded = 0;
  const int timeout_ms = static_cast<int>(opts.idle_seconds * 1000);
  while (recorded < opts.episodes) {
    auto frame = stream->Next(timeout_ms);
    if (!frame) {
      if (writer) (void)writer->Finish();
      return Fail(fmt::format("no frame of world {} at {} within {} s ({} episodes recorded)",
                              opts.world, opts.stream, opts.idle_seconds, recorded));
    }
    if (auto s = obs.Take(*frame->mutable_observation()); !s.ok()) {
      Log(LineLevel::kWarning, "skipped a frame: " + s.message());
      continue;
    }
    if (!writer) {
      pong::dataset::DatasetInfo info;
      info.dataset_id = opts.dataset_id;
      info.observations = *format;
      info.width = obs.frame().width();
      info.height = obs.frame().height();
      info.algorithm_name = "stream";
      info.author = opts.author;
      info.recorded_by = "pong-record";
      auto created = pong::dataset::DatasetWriter::Create(opts.root, info);
      if (!created.ok()) return Fail(created.status().message());
      writer = std::move(created).value();
    }
    if (obs.step == 0) {
      // A reset frame: an episode left unfinished is kept, cut short.
      if (auto s = writer->BeginEpisode(origin, std::nullopt, obs.episode, obs.frame()); !s.ok()) {
        return Fail(s.message());
      }
      expected_step = 1;
      continue;
    }
    if (!writer->in_episode()) continue;  // before the first reset frame, or after a gap
    if (obs.step != expected_step || obs.episode != writer->episode().world_episode) {
      Log(LineLevel::kWarning,
          fmt::format("world {} episode {}: the stream dropped frames (step {} after {}); the "
                      "episode is not recorded",
                      opts.world, writer->episode().world_episode, obs.step, expected_step - 1));
      writer->DiscardEpisode();
      continue;
    }
    const int action = static_cast<int>(frame->action()) - 1;  // the wire's index + 1
    if (action < 0 || action > 2) {
      Log(LineLevel::kWarning,
          fmt::format("step {} carries no action; the episode is not recorded", obs.step));
      writer->DiscardEpisode();
      continue;
    }
    writer->AddStep(action, obs.frame(), obs.reward, obs.terminated, obs.truncated, obs.step);
    ++expected_step;
    if (obs.episode_over()) {
      if (auto s = writer->EndEpisode(); !s.ok()) return Fail(s.message());
      ++recorded;
      Log(LineLevel::kNote, fmt::format("episode {}: {} steps recorded", obs.episode, obs.step));
    }
  }
  Log(LineLevel::kNote, fmt::format("{}: {} episodes, {} steps", writer->directory(),
                                    writer->total_episodes(), writer->total_steps()));
  return 0;
}

}  // namespace

int main(int argc, char** argv) try {
  RecordOptions opts;
  CLI::App app{
      "pong-record: record a world's episodes from a pong-server's frame stream as a "
      "Minari-layout dataset"};
  app.add_option("--stream", opts.stream, "The server's stream endpoint")->capture_default_str();
  app.add_option("--world", opts.world, "The world to record")->required();
  app.add_option("--record-dataset", opts.root, "The datasets' root directory")->required();
  app.add_option("--dataset-id", opts.dataset_id, "The dataset id")->capture_default_str();
  app.add_option("--dataset-observations", opts.observations,
                 "Observations stored as 200 x 300 uint8 pixels (0/1) or as the packed bits")
      ->capture_default_str()
      ->check(CLI::IsMember({"pixels", "packed"}));
  app.add_option("--dataset-author", opts.author, "The author named in metadata.json");
  app.add_option("--episodes", opts.episodes, "Episodes to record, then exit")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--world-seed", opts.world_seed,
                 "The world's CreateWorld seed, recorded so that pong-dataset replay can "
                 "replay the episodes (without it they are not replayable)");
  app.add_option("--world-config", opts.world_config,
                 "The world's CreateWorld overrides as pong.v1.WorldConfig JSON")
      ->capture_default_str();
  app.add_option("--idle-timeout", opts.idle_seconds,
                 "Give up after this many seconds without a frame of the world")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--log-format", opts.log_format,
                 "Log lines as text or as one JSON object per line (for log collectors)")
      ->capture_default_str()
      ->check(CLI::IsMember({"text", "json"}));
  pong::client::AddCurveKeyFlags(app, opts.key_files);
  CLI11_PARSE(app, argc, argv);
  (void)pong::metrics::SetLogFormat(opts.log_format);  // the flag's check admits valid names only
  return Record(opts);
} catch (const std::exception& e) {  // the libraries' (ZeroMQ, CLI11, JSON), not ours
  return Fail(e.what());
}
