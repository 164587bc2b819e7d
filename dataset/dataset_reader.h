#pragma once

// DatasetReader: reads a dataset DatasetWriter wrote (or pong_client.datasets' recorder), for
// the replay check and the merge. Every error names the file and, for an episode, the episode
// ("<dir>/data/main_data.hdf5: episode_3: dataset 'rewards' is missing"): a truncated or
// corrupt file gives a kDataLoss Status, never a crash.

#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

#include "dataset/episode.h"
#include "dataset/hdf5.h"
#include "dataset/metadata.h"
#include "pong/common/bit_frame.h"
#include "pong/common/status.h"

namespace pong::dataset {

class DatasetReader {
 public:
  // Opens the dataset directory <root>/<dataset_id> (holding metadata.json and data/).
  static p2p::Result<DatasetReader> Open(const std::string& dataset_directory);

  const nlohmann::json& metadata() const { return metadata_; }
  const DatasetInfo& info() const { return info_; }
  const std::string& path() const { return path_; }
  // Episodes in the file (the groups episode_0 .. episode_<n-1>).
  int64_t episodes() const { return episodes_; }
  // Episode `id`, frames packed whatever the file stores.
  p2p::Result<Episode> ReadEpisode(int64_t id) const;

 private:
  DatasetReader() = default;
  nlohmann::json metadata_;
  DatasetInfo info_;
  std::string path_;
  h5::Handle file_;
  int64_t episodes_ = 0;
};

}  // namespace pong::dataset
