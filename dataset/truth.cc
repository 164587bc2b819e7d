#include "dataset/truth.h"

#include <fmt/format.h>

#include <cstring>
#include <limits>
#include <map>
#include <utility>
#include <vector>

#include "dataset/dataset_reader.h"
#include "dataset/dataset_writer.h"
#include "dataset/replay.h"

namespace pong::dataset {
namespace {

constexpr double kAbsent = std::numeric_limits<double>::quiet_NaN();

// One episode's truth as it is read, frame by frame: per object (in the order the server
// first names them) its box (left, top, right, bottom, inclusive px) and velocity (px/step),
// NaN on the frames it is absent.
struct EpisodeTruth {
  std::vector<std::string> names;
  std::map<std::string, std::pair<std::vector<double>, std::vector<double>>> rows;
  size_t frames = 0;

  void Add(const v1::GroundTruth& truth) {
    for (const v1::TrueObject& object : truth.objects()) {
      auto [it, fresh] = rows.try_emplace(object.name());
      if (fresh) {
        names.push_back(object.name());
        it->second.first.assign(frames * 4, kAbsent);
        it->second.second.assign(frames * 2, kAbsent);
      }
      auto& [box, velocity] = it->second;
      box.insert(box.end(), {object.x(), object.y(), object.x() + object.width() - 1,
                             object.y() + object.height() - 1});
      velocity.insert(velocity.end(), {object.vx(), object.vy()});
    }
    ++frames;
    for (auto& [name, columns] : rows) {  // objects gone this frame
      columns.first.resize(frames * 4, kAbsent);
      columns.second.resize(frames * 2, kAbsent);
    }
  }

  std::vector<InfoColumn> Columns() const {
    std::vector<InfoColumn> columns;
    for (const std::string& name : names) {
      const auto& [box, velocity] = rows.at(name);
      InfoColumn b{.path = "truth/" + name + "/box",
                   .type = InfoColumn::Type::kFloat64,
                   .row_shape = {4},
                   .rows = frames,
                   .bytes = {}};
      b.bytes.resize(box.size() * sizeof(double));
      std::memcpy(b.bytes.data(), box.data(), b.bytes.size());
      InfoColumn v{.path = "truth/" + name + "/velocity",
                   .type = InfoColumn::Type::kFloat64,
                   .row_shape = {2},
                   .rows = frames,
                   .bytes = {}};
      v.bytes.resize(velocity.size() * sizeof(double));
      std::memcpy(v.bytes.data(), velocity.data(), v.bytes.size());
      columns.push_back(std::move(b));
      columns.push_back(std::move(v));
    }
    return columns;
  }
};

}  // namespace

p2p::Result<TruthReport> AddTruth(const std::string& dataset_directory, client::Client& client,
                                  const std::function<void(const std::string&)>& log) {
  std::vector<std::pair<int64_t, std::vector<InfoColumn>>> written;
  TruthReport report;
  int64_t episodes = 0;
  int gzip_level = 0;
  {  // the reader closes the file before it is opened for writing
    auto reader = DatasetReader::Open(dataset_directory);
    if (!reader.ok()) return reader.status();
    episodes = reader->episodes();
    gzip_level = reader->info().gzip_level;
    std::map<int64_t, EpisodeTruth> open;
    ReplayHooks hooks;
    hooks.frame = [&](int64_t id, size_t t, uint64_t world) -> p2p::Status {
      auto truth = client.GetGroundTruth(world);
      if (!truth.ok()) {
        if (truth.status().code() == p2p::StatusCode::kFailedPrecondition) {
          return p2p::FailedPrecondition(fmt::format(
              "{} does not serve ground truth ({}): start pong-server with --ground-truth",
              client.endpoint(), truth.status().message()));
        }
        return truth.status();
      }
      EpisodeTruth& episode = open[id];
      if (t == 0) episode = EpisodeTruth{};
      episode.Add(*truth);
      return p2p::Status::Ok();
    };
    hooks.episode = [&](int64_t id) {
      EpisodeTruth& episode = open[id];
      report.frames += static_cast<int64_t>(episode.frames);
      written.emplace_back(id, episode.Columns());
      open.erase(id);
      return p2p::Status::Ok();
    };
    auto replayed = Replay(*reader, client, log, hooks);
    if (!replayed.ok()) return replayed.status();
  }
  if (auto s = WriteEpisodeInfos(dataset_directory, written, gzip_level); !s.ok()) return s;
  report.episodes_with_truth = static_cast<int64_t>(written.size());
  report.episodes_without = episodes - report.episodes_with_truth;
  return report;
}

}  // namespace pong::dataset
