#pragma once

// Episode: one recorded episode in memory, as the writer buffers it and the reader returns it.
// Frames are kept packed (pong/common/bit_frame.h, 7,500 bytes for 300 x 200) whatever the
// file stores; T steps have T + 1 frames (the reset's first).

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace pong::dataset {

// Where an episode was played: what a replay needs to play it again on a fresh world.
struct EpisodeOrigin {
  // Episodes with the same key were played one after the other on one world; a replay runs
  // them in their order (an unseeded reset continues the world's random streams).
  std::string world_key;
  // The world's CreateWorld: its seed and its configuration, pong.v1.WorldConfig as JSON
  // (protobuf's JSON mapping; unset fields take the server's defaults).
  uint64_t world_seed = 0;
  std::string world_config = "{}";
  // Whether seed and configuration are known (a stream recording without --world-seed is not
  // replayable).
  bool replayable = true;
  // Sort key of the episode's world when shards are merged (an experiment's unit index).
  int64_t unit = 0;
};

struct Episode {
  EpisodeOrigin origin;
  std::optional<uint64_t> reset_seed;  // the Reset's seed, when it had one (Minari's `seed`)
  uint32_t world_episode = 0;          // the server's episode number (1 = the world's first)
  // Ended by a reset before the world ended it: its last step is marked truncated.
  bool cut_short = false;
  int width = 0;
  int height = 0;
  std::vector<uint8_t> frames;   // (steps + 1) packed frames, back to back
  std::vector<int64_t> actions;  // 0 = up, 1 = down, 2 = steady
  std::vector<double> rewards;
  std::vector<uint8_t> terminations;  // 0/1
  std::vector<uint8_t> truncations;   // 0/1
  std::vector<int64_t> world_steps;   // (steps + 1) the server's step counter per frame
  // Extra attributes of the episode group (e.g. the agent's hits and variables).
  std::vector<std::pair<std::string, int64_t>> int_attributes;
  std::vector<std::pair<std::string, std::string>> string_attributes;

  size_t steps() const { return actions.size(); }
};

}  // namespace pong::dataset
