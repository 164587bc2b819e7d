#pragma once

// The replay check: plays a dataset's recorded actions on fresh worlds of a pong-server and
// compares every frame, reward and episode end with the recording. Episodes of one world
// (EpisodeOrigin::world_key) are replayed in order on one new world created with the recorded
// seed and configuration, since an unseeded reset continues the world's random streams; an
// episode whose world's earlier episodes are missing (a stream recording that began late) is
// reported unreplayable unless its reset had a seed.

#include <cstdint>
#include <functional>
#include <string>

#include "dataset/dataset_reader.h"
#include "pong/client/client.h"
#include "pong/common/status.h"

namespace pong::dataset {

struct ReplayReport {
  int64_t episodes_replayed = 0;  // every frame as recorded
  int64_t steps_replayed = 0;
  int64_t episodes_differing = 0;
  int64_t episodes_unreplayable = 0;
};

// What a replay tells its caller as it goes (each may be empty): `frame` after frame `t` of
// dataset episode `id` (0 = the reset's) matched the recording, with the world it plays on;
// `episode` once episode `id` is replayed as recorded to its end. An error from either stops
// the replay with it.
struct ReplayHooks {
  std::function<p2p::Status(int64_t id, size_t t, uint64_t world_id)> frame;
  std::function<p2p::Status(int64_t id)> episode;
};

// Replays every episode of `reader` on `client`; one line per finding on `log` (a differing
// frame: the episode, the step and how many pixels differ). An error Status only when the
// dataset or the server fails (a server error, an unreadable episode), or a hook does.
p2p::Result<ReplayReport> Replay(const DatasetReader& reader, client::Client& client,
                                 const std::function<void(const std::string&)>& log,
                                 const ReplayHooks& hooks = {});

}  // namespace pong::dataset
