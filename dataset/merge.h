#pragma once

// Merging the datasets of a sharded recording (each shard's --record-dataset under its own
// root) into one: every episode of every source, ordered by its world's unit (an experiment's
// trial index), then by source, then by its id in the source. So the shards of a sharded
// experiment merge into the dataset the unsharded run records.

#include <cstdint>
#include <string>
#include <vector>

#include "pong/common/status.h"

namespace pong::dataset {

struct MergeReport {
  int64_t episodes = 0;
  int64_t steps = 0;
  std::string directory;  // the merged dataset's
};

// Merges the dataset directories `sources` (<root>/<dataset_id> each) into
// <out_root>/<dataset_id> (`dataset_id` empty: the first source's). The sources must store
// observations alike (format and frame size): kInvalidArgument naming the one that differs.
p2p::Result<MergeReport> MergeDatasets(const std::vector<std::string>& sources,
                                       const std::string& out_root, const std::string& dataset_id);

}  // namespace pong::dataset
