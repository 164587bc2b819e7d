// pong-dataset: the replay check, the merge of shards and a summary of Minari-layout datasets
// (docs/DATASETS.md).
//
//   pong-dataset replay DIR --server ENDPOINT   replays every episode's actions on fresh worlds
//                                               and compares the frames: exit 0 when all match
//   pong-dataset add-truth DIR --server ENDPOINT
//                                               replays every episode on a server with
//                                               --ground-truth and adds infos/truth/...
//   pong-dataset merge --out ROOT [--dataset-id ID] DIR...
//   pong-dataset info DIR                       episodes, steps, each episode's origin

#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include <cstdio>
#include <string>
#include <vector>

#include "client/flags/curve_key_flags.h"
#include "dataset/dataset_reader.h"
#include "dataset/merge.h"
#include "dataset/replay.h"
#include "dataset/truth.h"
#include "pong/client/client.h"

namespace {

int Fail(const std::string& message) {
  fmt::print(stderr, "pong-dataset: {}\n", message);
  return 1;
}

int RunReplay(const std::string& directory, const std::string& endpoint,
              const pong::client::CurveKeyFiles& key_files) {
  auto reader = pong::dataset::DatasetReader::Open(directory);
  if (!reader.ok()) return Fail(reader.status().message());
  pong::client::ClientOptions options{.client_name = "pong-dataset"};
  if (auto s = pong::client::LoadCurveKeys(key_files, options); !s.ok()) return Fail(s.message());
  auto client = pong::client::Client::Connect(endpoint, options);
  if (!client.ok()) return Fail(client.status().message());
  auto report = pong::dataset::Replay(*reader, *client,
                                      [](const std::string& line) { fmt::print("{}\n", line); });
  if (!report.ok()) return Fail(report.status().message());
  fmt::print("{}: {} episodes ({} steps) replayed as recorded, {} differ, {} not replayable\n",
             directory, report->episodes_replayed, report->steps_replayed,
             report->episodes_differing, report->episodes_unreplayable);
  return report->episodes_differing == 0 && report->episodes_unreplayable == 0 ? 0 : 1;
}

int RunAddTruth(const std::string& directory, const std::string& endpoint,
                const pong::client::CurveKeyFiles& key_files) {
  pong::client::ClientOptions options{.client_name = "pong-dataset"};
  if (auto s = pong::client::LoadCurveKeys(key_files, options); !s.ok()) return Fail(s.message());
  auto client = pong::client::Client::Connect(endpoint, options);
  if (!client.ok()) return Fail(client.status().message());
  auto report = pong::dataset::AddTruth(directory, *client,
                                        [](const std::string& line) { fmt::print("{}\n", line); });
  if (!report.ok()) return Fail(report.status().message());
  fmt::print("{}: ground truth added to {} episodes ({} frames), {} left without\n", directory,
             report->episodes_with_truth, report->frames, report->episodes_without);
  return 0;
}

int RunMerge(const std::vector<std::string>& sources, const std::string& out,
             const std::string& dataset_id) {
  auto report = pong::dataset::MergeDatasets(sources, out, dataset_id);
  if (!report.ok()) return Fail(report.status().message());
  fmt::print("{}: {} episodes, {} steps from {} datasets\n", report->directory, report->episodes,
             report->steps, sources.size());
  return 0;
}

int RunInfo(const std::string& directory) {
  auto reader = pong::dataset::DatasetReader::Open(directory);
  if (!reader.ok()) return Fail(reader.status().message());
  const auto& info = reader->info();
  fmt::print("{}: dataset {}, {} observations {} x {}, {} episodes\n", directory, info.dataset_id,
             pong::dataset::ObservationFormatName(info.observations), info.width, info.height,
             reader->episodes());
  int64_t steps = 0;
  for (int64_t id = 0; id < reader->episodes(); ++id) {
    auto e = reader->ReadEpisode(id);
    if (!e.ok()) return Fail(e.status().message());
    steps += static_cast<int64_t>(e->steps());
    fmt::print(
        "episode_{}: {} steps, return {}, world '{}' episode {}{}\n", id, e->steps(),
        [&] {
          double sum = 0;
          for (double r : e->rewards) sum += r;
          return sum;
        }(),
        e->origin.world_key, e->world_episode, e->cut_short ? ", cut short" : "");
  }
  fmt::print("{} steps\n", steps);
  return 0;
}

}  // namespace

int main(int argc, char** argv) try {
  CLI::App app{"pong-dataset: replay check, merge and summary of Minari-layout datasets"};
  app.require_subcommand(1);

  // A command that replays a dataset's episodes on a server.
  struct ServerCommand {
    std::string dataset;
    std::string endpoint = "tcp://127.0.0.1:5555";
    pong::client::CurveKeyFiles key_files;
  };
  const auto add_server_command = [&app](const std::string& name, const std::string& about,
                                         ServerCommand& command) {
    auto* sub = app.add_subcommand(name, about);
    sub->add_option("dataset", command.dataset, "The dataset directory <root>/<dataset_id>")
        ->required();
    sub->add_option("--server", command.endpoint, "The server's request endpoint")
        ->capture_default_str();
    pong::client::AddCurveKeyFlags(*sub, command.key_files);
    return sub;
  };
  ServerCommand replay_command;
  auto* replay = add_server_command(
      "replay",
      "Replay every episode's actions on fresh worlds; exit 1 unless every frame, "
      "reward and episode end is as recorded",
      replay_command);
  ServerCommand truth_command;
  auto* add_truth = add_server_command(
      "add-truth",
      "Replay every episode on a server started with --ground-truth and add its ground truth "
      "per frame (infos/truth/<object>/box and velocity) to the episodes that replay as "
      "recorded",
      truth_command);
  std::vector<std::string> sources;
  std::string out;
  std::string dataset_id;
  auto* merge = app.add_subcommand("merge", "Merge the datasets of a sharded recording");
  merge->add_option("datasets", sources, "The shards' dataset directories")->required();
  merge->add_option("--out", out, "The merged dataset's root directory")->required();
  merge->add_option("--dataset-id", dataset_id, "The merged dataset's id (default: the first's)");

  std::string info_dir;
  auto* info = app.add_subcommand("info", "Print a dataset's episodes");
  info->add_option("dataset", info_dir, "The dataset directory <root>/<dataset_id>")->required();
  CLI11_PARSE(app, argc, argv);

  if (replay->parsed()) {
    return RunReplay(replay_command.dataset, replay_command.endpoint, replay_command.key_files);
  }
  if (add_truth->parsed()) {
    return RunAddTruth(truth_command.dataset, truth_command.endpoint, truth_command.key_files);
  }
  if (merge->parsed()) return RunMerge(sources, out, dataset_id);
  return RunInfo(info_dir);
} catch (const std::exception& e) {  // the libraries' (ZeroMQ, CLI11, JSON), not ours
  std::fprintf(stderr, "pong-dataset: %s\n", e.what());
  return 1;
}
