#pragma once

// DatasetWriter: records episodes into a dataset in the layout of Farama's Minari (its dataset
// standard as of Minari 0.5.3, docs/DATASETS.md):
//
//   <root>/<dataset_id>/data/main_data.hdf5   one group episode_<i> per episode
//   <root>/<dataset_id>/metadata.json         dataset_id, total_episodes, total_steps, spaces
//
// Each episode is buffered in memory (packed frames) and written when it ends: its group,
// chunked and gzip-compressed, then the file flushed and metadata.json replaced atomically. A
// recording killed mid-episode therefore leaves every finished episode readable. No heap
// allocation per step once the buffers have grown to an episode's length. Not thread-safe; writers
// on different threads may run at once (their HDF5 calls take h5::LibraryMutex()).

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "dataset/episode.h"
#include "dataset/metadata.h"
#include "pong/common/bit_frame.h"
#include "pong/common/status.h"

namespace pong::dataset {

class DatasetWriter {
 public:
  // Creates <root>/<info.dataset_id>/ with an empty dataset. kInvalidArgument for a bad id or
  // frame size, kFailedPrecondition when that dataset exists already (pick another id or
  // remove it), kDataLoss when the files cannot be written.
  static p2p::Result<std::unique_ptr<DatasetWriter>> Create(const std::string& root,
                                                            const DatasetInfo& info);
  ~DatasetWriter();
  DatasetWriter(const DatasetWriter&) = delete;
  DatasetWriter& operator=(const DatasetWriter&) = delete;

  // Starts an episode at its reset frame. An episode still open is written first (cut short
  // unless its last step ended it).
  p2p::Status BeginEpisode(const EpisodeOrigin& origin, std::optional<uint64_t> reset_seed,
                           uint32_t world_episode, p2p::BitFrameView first_frame);
  // Adds one step: its action (0..2) and the outcome. CHECKs that an episode is open.
  void AddStep(int action, p2p::BitFrameView frame, double reward, bool terminated, bool truncated,
               uint32_t world_step);
  // The open episode's infos/ dataset at `path` ("objects/box" is infos/objects/box), created
  // empty at its first use in the episode with `type` and `row_shape`; add its rows as the
  // episode goes (InfoColumn::AddRow). The reference stays valid until the next Info call or
  // the episode's end. CHECKs that an episode is open and that a column used again in the
  // episode keeps its type and shape.
  InfoColumn& Info(const std::string& path, InfoColumn::Type type, std::vector<size_t> row_shape);
  // An extra attribute of episode `id`'s group: the open episode's (its id is
  // total_episodes()) or one written already (then written at once).
  p2p::Status SetAttribute(int64_t id, const std::string& name, int64_t value);
  p2p::Status SetAttribute(int64_t id, const std::string& name, const std::string& value);
  // Writes the open episode (cut_short: it ends before the world ended it) and flushes.
  p2p::Status EndEpisode(bool cut_short = false);
  // Writes the open episode, if any (cut short unless its last step ended it).
  p2p::Status Finish();
  // Drops the open episode unwritten (a run that is rerun from its start).
  void DiscardEpisode() { open_ = false; }
  // Writes an episode read elsewhere (a merge), with the next id.
  p2p::Status WriteEpisode(const Episode& episode);

  bool in_episode() const { return open_; }
  // The open episode (valid while in_episode()).
  const Episode& episode() const { return episode_; }
  int64_t total_episodes() const { return total_episodes_; }
  int64_t total_steps() const { return total_steps_; }
  const std::string& directory() const { return directory_; }

 private:
  struct File;
  DatasetWriter(std::string directory, DatasetInfo info, std::unique_ptr<File> file);
  p2p::Status WriteMetadata();
  template <typename T>
  p2p::Status SetWrittenAttribute(int64_t id, const std::string& name, const T& value);

  std::string directory_;
  DatasetInfo info_;
  std::unique_ptr<File> file_;
  Episode episode_;
  bool open_ = false;
  int64_t total_episodes_ = 0;
  int64_t total_steps_ = 0;
  std::vector<uint8_t> pixels_;  // unpacked frames of the episode being written
  nlohmann::json metadata_;      // metadata.json but the totals (its spaces are large)
};

// Adds datasets under infos/ of episodes already written to the dataset at
// `dataset_directory` (<root>/<dataset_id>), replacing those of the same paths: `episodes`
// pairs an episode id with its columns (T + 1 or T rows each), gzip-compressed at
// `gzip_level`. Each episode is flushed when written: an interrupted call leaves the episodes
// before it complete. kDataLoss naming the file and the episode when one cannot be written.
p2p::Status WriteEpisodeInfos(
    const std::string& dataset_directory,
    const std::vector<std::pair<int64_t, std::vector<InfoColumn>>>& episodes, int gzip_level);

}  // namespace pong::dataset
