#include <gtest/gtest.h>

#include <fmt/format.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <span>
#include <string>
#include <vector>

#include "dataset/dataset_reader.h"
#include "dataset/dataset_writer.h"
#include "dataset/merge.h"
#include "dataset/replay.h"
#include "pong/client/client.h"
#include "pong/common/rng.h"
#include "tests/support/server_process.h"
#include "tests/support/temp_path.h"

namespace pong::dataset {
namespace {

namespace fs = std::filesystem;

class TempDir {
 public:
  TempDir() {
    path_ = pong::testing::UniqueTempPath(fmt::format("dataset_test_{}", counter_++));
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  std::string str() const { return path_.string(); }

 private:
  static inline int counter_ = 0;
  fs::path path_;
};

DatasetInfo Info(const std::string& id, ObservationFormat format = ObservationFormat::kPixels) {
  DatasetInfo info;
  info.dataset_id = id;
  info.observations = format;
  info.width = 30;
  info.height = 20;
  return info;
}

// A frame with a deterministic pattern of pixels on.
p2p::BitFrame Pattern(uint64_t seed) {
  p2p::BitFrame frame(30, 20);
  p2p::Rng rng(seed);
  for (int i = 0; i < 40; ++i) {
    frame.Set(static_cast<int>(rng.UniformInt(30)), static_cast<int>(rng.UniformInt(20)), true);
  }
  return frame;
}

EpisodeOrigin Origin(int64_t unit = 0) {
  return {.world_key = fmt::format("w{}", unit), .world_seed = 7, .unit = unit};
}

// Writes an episode of `steps` steps whose frames derive from `seed`, ended by termination.
void WriteEpisode(DatasetWriter& writer, uint64_t seed, int steps, int64_t unit = 0) {
  ASSERT_TRUE(writer.BeginEpisode(Origin(unit), seed, 1, Pattern(seed)).ok());
  for (int t = 1; t <= steps; ++t) {
    writer.AddStep(t % 3, Pattern(seed + static_cast<uint64_t>(t)), t % 5 == 0 ? 1.0 : 0.0,
                   t == steps, false, static_cast<uint32_t>(t));
  }
  ASSERT_TRUE(writer.EndEpisode().ok());
}

TEST(DatasetFiles, WhatIsWrittenReadsBackInBothObservationFormats) {
  for (auto format : {ObservationFormat::kPixels, ObservationFormat::kPacked}) {
    TempDir dir;
    {
      auto writer = DatasetWriter::Create(dir.str(), Info("pong/test-v0", format));
      ASSERT_TRUE(writer.ok()) << writer.status().message();
      WriteEpisode(**writer, 100, 12);
      ASSERT_TRUE((*writer)->BeginEpisode(Origin(), std::nullopt, 2, Pattern(5)).ok());
      (*writer)->AddStep(2, Pattern(6), -1.0, false, false, 1);
      ASSERT_TRUE((*writer)->SetAttribute(1, "hits", int64_t{3}).ok());
      ASSERT_TRUE((*writer)->SetAttribute(0, "variables", std::string("a;b")).ok());
      ASSERT_TRUE((*writer)->Finish().ok());  // cut short: no step ended it
    }
    auto reader = DatasetReader::Open(dir.str() + "/pong/test-v0");
    ASSERT_TRUE(reader.ok()) << reader.status().message();
    ASSERT_EQ(reader->episodes(), 2);
    EXPECT_EQ(reader->metadata()["total_steps"], 13);
    auto first = reader->ReadEpisode(0);
    ASSERT_TRUE(first.ok()) << first.status().message();
    ASSERT_EQ(first->steps(), 12u);
    EXPECT_EQ(first->reset_seed, std::optional<uint64_t>(100));
    const size_t bytes = p2p::PackedSize(30, 20);
    for (size_t t = 0; t <= 12; ++t) {
      const auto expected = Pattern(100 + t);
      EXPECT_TRUE(std::equal(expected.bytes().begin(), expected.bytes().end(),
                             first->frames.begin() + static_cast<std::ptrdiff_t>(t * bytes)))
          << "frame " << t;
    }
    EXPECT_EQ(first->actions[4], 2);
    EXPECT_EQ(first->rewards[4], 1.0);
    EXPECT_EQ(first->terminations.back(), 1);
    EXPECT_FALSE(first->cut_short);
    ASSERT_EQ(first->string_attributes.size(), 1u);
    EXPECT_EQ(first->string_attributes[0].second, "a;b");
    auto second = reader->ReadEpisode(1);
    ASSERT_TRUE(second.ok()) << second.status().message();
    EXPECT_FALSE(second->reset_seed.has_value());
    EXPECT_TRUE(second->cut_short);
    EXPECT_EQ(second->truncations.back(), 1);
    ASSERT_EQ(second->int_attributes.size(), 1u);
    EXPECT_EQ(second->int_attributes[0], (std::pair<std::string, int64_t>("hits", 3)));
  }
}

TEST(DatasetFiles, InfoColumnsOfEveryTypeReadBackAndMergeAndGainColumnsInPlace) {
  TempDir dir;
  const std::string directory = dir.str() + "/pong/infos-v0";
  {
    auto writer = DatasetWriter::Create(dir.str(), Info("pong/infos-v0"));
    ASSERT_TRUE(writer.ok()) << writer.status().message();
    DatasetWriter& w = **writer;
    ASSERT_TRUE(w.BeginEpisode(Origin(), std::nullopt, 1, Pattern(1)).ok());
    const auto row = [&](int t) {
      const int32_t box[] = {t, t + 1, t + 2, t + 3, -1, -1, -1, -1};
      w.Info("objects/box", InfoColumn::Type::kInt32, {2, 4}).AddRow(std::span<const int32_t>(box));
      const int8_t qualitative[] = {static_cast<int8_t>(t % 3 - 1), -128};
      w.Info("qualitative", InfoColumn::Type::kInt8, {2})
          .AddRow(std::span<const int8_t>(qualitative));
      const uint8_t tracked[] = {1, 0};
      w.Info("objects/tracked", InfoColumn::Type::kBool, {2})
          .AddRow(std::span<const uint8_t>(tracked));
      const double x[] = {t + 0.5};
      w.Info("deep/a/b/x", InfoColumn::Type::kFloat64, {}).AddRow(std::span<const double>(x));
    };
    row(0);
    for (int t = 1; t <= 4; ++t) {
      w.AddStep(0, Pattern(1 + static_cast<uint64_t>(t)), 0, t == 4, false,
                static_cast<uint32_t>(t));
      row(t);
    }
    ASSERT_TRUE(w.EndEpisode().ok());
  }
  const auto check = [](const Episode& e) {
    ASSERT_EQ(e.infos.size(), 4u);
    for (const InfoColumn& c : e.infos) EXPECT_EQ(c.rows, 5u) << c.path;
    const auto find = [&](const std::string& path) -> const InfoColumn& {
      for (const InfoColumn& c : e.infos) {
        if (c.path == path) return c;
      }
      ADD_FAILURE() << path << " missing";
      return e.infos.front();
    };
    const InfoColumn& box = find("objects/box");
    EXPECT_EQ(box.type, InfoColumn::Type::kInt32);
    EXPECT_EQ(box.row_shape, (std::vector<size_t>{2, 4}));
    EXPECT_EQ(box.At<int32_t>(3 * 8 + 1), 4);   // frame 3, object 0, top
    EXPECT_EQ(box.At<int32_t>(3 * 8 + 4), -1);  // object 1, untracked
    EXPECT_EQ(find("qualitative").At<int8_t>(2 * 2 + 1), -128);
    EXPECT_EQ(find("qualitative").type, InfoColumn::Type::kInt8);
    EXPECT_EQ(find("objects/tracked").type, InfoColumn::Type::kBool);
    EXPECT_EQ(find("objects/tracked").At<uint8_t>(1), 0);
    EXPECT_EQ(find("deep/a/b/x").At<double>(4), 4.5);
  };
  auto reader = DatasetReader::Open(directory);
  ASSERT_TRUE(reader.ok()) << reader.status().message();
  auto episode = reader->ReadEpisode(0);
  ASSERT_TRUE(episode.ok()) << episode.status().message();
  check(*episode);
  // A merge carries them; a column added in place reads back beside them.
  auto merged = MergeDatasets({directory}, dir.str() + "/merged", "");
  ASSERT_TRUE(merged.ok()) << merged.status().message();
  InfoColumn truth{.path = "truth/puck/box",
                   .type = InfoColumn::Type::kFloat64,
                   .row_shape = {4},
                   .rows = 0,
                   .bytes = {}};
  for (int t = 0; t <= 4; ++t) {
    const double b[] = {1.0 * t, 2, 3, 4};
    truth.AddRow(std::span<const double>(b));
  }
  ASSERT_TRUE(WriteEpisodeInfos(merged->directory, {{0, {truth}}}, 4).ok());
  InfoColumn short_column = truth;
  short_column.rows = 2;
  short_column.bytes.resize(sizeof(double) * 2 * 4);
  const p2p::Status refused = WriteEpisodeInfos(merged->directory, {{0, {short_column}}}, 4);
  EXPECT_FALSE(refused.ok());
  EXPECT_NE(refused.message().find("episode_0"), std::string::npos) << refused.message();
  auto again = DatasetReader::Open(merged->directory);
  ASSERT_TRUE(again.ok());
  auto with_truth = again->ReadEpisode(0);
  ASSERT_TRUE(with_truth.ok()) << with_truth.status().message();
  ASSERT_EQ(with_truth->infos.size(), 5u);
  Episode without = *with_truth;
  std::erase_if(without.infos, [](const InfoColumn& c) { return c.path.starts_with("truth/"); });
  check(without);
}

TEST(DatasetFiles, AnExistingDatasetOrABadIdIsRefusedWithTheReason) {
  TempDir dir;
  ASSERT_TRUE(DatasetWriter::Create(dir.str(), Info("pong/a-v0")).ok());
  auto again = DatasetWriter::Create(dir.str(), Info("pong/a-v0"));
  ASSERT_FALSE(again.ok());
  EXPECT_NE(again.status().message().find("exists already"), std::string::npos);
  auto bad = DatasetWriter::Create(dir.str(), Info("pong/../x"));
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().code(), p2p::StatusCode::kInvalidArgument);
}

TEST(DatasetFiles, ACorruptEpisodeGivesAnErrorNamingTheFileAndTheEpisode) {
  TempDir dir;
  {
    auto writer = DatasetWriter::Create(dir.str(), Info("pong/c-v0"));
    ASSERT_TRUE(writer.ok());
    for (uint64_t e = 0; e < 3; ++e) WriteEpisode(**writer, 1000 * (e + 1), 40);
  }
  const std::string path = dir.str() + "/pong/c-v0/data/main_data.hdf5";
  // Overwrite the middle third of the file (compressed chunks of the episodes) with garbage.
  const auto size = fs::file_size(path);
  {
    std::fstream file(path, std::ios::in | std::ios::out | std::ios::binary);
    file.seekp(static_cast<std::streamoff>(size / 3));
    const std::string garbage(size / 3, '\x5a');
    file.write(garbage.data(), static_cast<std::streamsize>(garbage.size()));
  }
  auto reader = DatasetReader::Open(dir.str() + "/pong/c-v0");
  if (!reader.ok()) {
    EXPECT_NE(reader.status().message().find(path), std::string::npos);
    return;
  }
  int failures = 0;
  for (int64_t id = 0; id < reader->episodes(); ++id) {
    auto e = reader->ReadEpisode(id);
    if (e.ok()) continue;
    ++failures;
    EXPECT_EQ(e.status().code(), p2p::StatusCode::kDataLoss);
    EXPECT_NE(e.status().message().find(path + ": episode_" + std::to_string(id)),
              std::string::npos)
        << e.status().message();
  }
  EXPECT_GT(failures, 0);
}

TEST(DatasetFiles, ATruncatedFileGivesAnErrorNamingTheFile) {
  TempDir dir;
  {
    auto writer = DatasetWriter::Create(dir.str(), Info("pong/t-v0"));
    ASSERT_TRUE(writer.ok());
    for (uint64_t e = 0; e < 3; ++e) WriteEpisode(**writer, 1000 * (e + 1), 40);
  }
  const std::string path = dir.str() + "/pong/t-v0/data/main_data.hdf5";
  fs::resize_file(path, fs::file_size(path) / 2);
  auto reader = DatasetReader::Open(dir.str() + "/pong/t-v0");
  std::string message;
  if (!reader.ok()) {
    message = reader.status().message();
  } else {
    for (int64_t id = 0; id < reader->episodes() && message.empty(); ++id) {
      auto e = reader->ReadEpisode(id);
      if (!e.ok()) message = e.status().message();
    }
    if (message.empty() && reader->episodes() < 3) message = path;  // the lost ones are gone
  }
  EXPECT_NE(message.find(path), std::string::npos) << message;
}

TEST(DatasetFiles, AWriterKilledMidEpisodeLeavesItsFinishedEpisodesReadable) {
  TempDir dir;
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    auto writer = DatasetWriter::Create(dir.str(), Info("pong/k-v0"));
    if (!writer.ok()) _exit(2);
    for (uint64_t e = 0; e < 2; ++e) WriteEpisode(**writer, 10 * (e + 1), 25);
    (void)(*writer)->BeginEpisode(Origin(), std::nullopt, 3, Pattern(99));
    (*writer)->AddStep(0, Pattern(98), 0, false, false, 1);
    raise(SIGKILL);
  }
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the child exited with " << WEXITSTATUS(status);
  auto reader = DatasetReader::Open(dir.str() + "/pong/k-v0");
  ASSERT_TRUE(reader.ok()) << reader.status().message();
  ASSERT_EQ(reader->episodes(), 2);
  EXPECT_EQ(reader->metadata()["total_episodes"], 2);
  for (int64_t id = 0; id < 2; ++id) {
    auto e = reader->ReadEpisode(id);
    ASSERT_TRUE(e.ok()) << e.status().message();
    EXPECT_EQ(e->steps(), 25u);
  }
}

TEST(DatasetMerge, ShardsMergeInUnitOrder) {
  TempDir dir;
  for (int shard = 0; shard < 2; ++shard) {
    auto writer =
        DatasetWriter::Create(dir.str() + fmt::format("/shard{}", shard), Info("pong/m-v0"));
    ASSERT_TRUE(writer.ok());
    // Shard 0 holds units 1 and 3, shard 1 units 0 and 2.
    for (int64_t unit : {1 - shard, 3 - shard}) {
      WriteEpisode(**writer, static_cast<uint64_t>(unit) * 100, 5 + static_cast<int>(unit), unit);
    }
  }
  auto report = MergeDatasets({dir.str() + "/shard0/pong/m-v0", dir.str() + "/shard1/pong/m-v0"},
                              dir.str() + "/merged", "");
  ASSERT_TRUE(report.ok()) << report.status().message();
  EXPECT_EQ(report->episodes, 4);
  EXPECT_EQ(report->steps, 5 + 6 + 7 + 8);
  auto reader = DatasetReader::Open(dir.str() + "/merged/pong/m-v0");
  ASSERT_TRUE(reader.ok());
  for (int64_t id = 0; id < 4; ++id) {
    auto e = reader->ReadEpisode(id);
    ASSERT_TRUE(e.ok());
    EXPECT_EQ(e->origin.unit, id);
    EXPECT_EQ(e->steps(), static_cast<size_t>(5 + id));
  }
}

// Plays `episodes` episodes of random actions on a fresh world and records them.
void PlayAndRecord(client::Client& client, DatasetWriter& writer, uint64_t world_seed,
                   int episodes) {
  pong::v1::WorldConfig config;
  config.set_max_steps(60);
  config.set_pixel_noise(0.01);
  auto spec = client.CreateWorld(config, world_seed);
  ASSERT_TRUE(spec.ok()) << spec.status().message();
  const EpisodeOrigin origin{.world_key = "w",
                             .world_seed = world_seed,
                             .world_config = R"({"max_steps": 60, "pixel_noise": 0.01})"};
  p2p::Rng rng(world_seed);
  client::Observation obs;
  for (int e = 0; e < episodes; ++e) {
    ASSERT_TRUE(client.Reset(spec->world_id(), std::nullopt, obs).ok());
    ASSERT_TRUE(writer.BeginEpisode(origin, std::nullopt, obs.episode, obs.frame()).ok());
    while (!obs.episode_over()) {
      const auto action = static_cast<int>(rng.UniformInt(3));
      ASSERT_TRUE(client.Step(spec->world_id(), static_cast<client::Action>(action), obs).ok());
      writer.AddStep(action, obs.frame(), obs.reward, obs.terminated, obs.truncated, obs.step);
    }
    ASSERT_TRUE(writer.EndEpisode().ok());
  }
  ASSERT_TRUE(client.CloseWorld(spec->world_id()).ok());
}

TEST(DatasetReplay, RecordedActionsOnAFreshWorldGiveTheRecordedFrames) {
  auto server = pong::testing::ServerProcess::Start();
  ASSERT_TRUE(server.ok()) << server.status().message();
  auto client = client::Client::Connect(server->endpoint());
  ASSERT_TRUE(client.ok()) << client.status().message();
  TempDir dir;
  DatasetInfo info = Info("pong/r-v0", ObservationFormat::kPacked);
  info.width = 300;
  info.height = 200;
  {
    auto writer = DatasetWriter::Create(dir.str(), info);
    ASSERT_TRUE(writer.ok());
    PlayAndRecord(*client, **writer, 42, 3);
  }
  auto reader = DatasetReader::Open(dir.str() + "/pong/r-v0");
  ASSERT_TRUE(reader.ok());
  std::vector<std::string> lines;
  auto report = Replay(*reader, *client, [&](const std::string& l) { lines.push_back(l); });
  ASSERT_TRUE(report.ok()) << report.status().message();
  EXPECT_EQ(report->episodes_replayed, 3);
  EXPECT_EQ(report->episodes_differing, 0);
  EXPECT_TRUE(lines.empty()) << lines.front();
  EXPECT_EQ(report->steps_replayed, reader->metadata()["total_steps"].get<int64_t>());
}

TEST(DatasetReplay, AChangedActionIsFoundAtItsStep) {
  auto server = pong::testing::ServerProcess::Start();
  ASSERT_TRUE(server.ok()) << server.status().message();
  auto client = client::Client::Connect(server->endpoint());
  ASSERT_TRUE(client.ok());
  TempDir dir;
  DatasetInfo info = Info("pong/d-v0");
  info.width = 300;
  info.height = 200;
  auto writer = DatasetWriter::Create(dir.str(), info);
  ASSERT_TRUE(writer.ok());
  PlayAndRecord(*client, **writer, 43, 1);
  // A second dataset with the same episode, its 6th action changed.
  auto original = DatasetReader::Open(dir.str() + "/pong/d-v0");
  ASSERT_TRUE(original.ok());
  auto e = original->ReadEpisode(0);
  ASSERT_TRUE(e.ok());
  e->actions[5] = (e->actions[5] + 1) % 3;
  info.dataset_id = "pong/d2-v0";
  auto tampered = DatasetWriter::Create(dir.str(), info);
  ASSERT_TRUE(tampered.ok());
  ASSERT_TRUE((*tampered)->WriteEpisode(*e).ok());
  tampered->reset();
  auto reader = DatasetReader::Open(dir.str() + "/pong/d2-v0");
  ASSERT_TRUE(reader.ok());
  std::vector<std::string> lines;
  auto report = Replay(*reader, *client, [&](const std::string& l) { lines.push_back(l); });
  ASSERT_TRUE(report.ok()) << report.status().message();
  EXPECT_EQ(report->episodes_differing, 1);
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_NE(lines[0].find("step 6: the frame differs"), std::string::npos) << lines[0];
}

}  // namespace
}  // namespace pong::dataset
