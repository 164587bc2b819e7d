#pragma once

// Episode: one recorded episode in memory, as the writer buffers it and the reader returns it.
// Frames are kept packed (pong/common/bit_frame.h, 7,500 bytes for 300 x 200) whatever the
// file stores; T steps have T + 1 frames (the reset's first).

#include <cstdint>
#include <cstring>
#include <optional>
#include <span>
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

// One dataset of an episode's infos/ group beyond world_step and world_episode (e.g. what the
// agent perceived, docs/DATASETS.md "Infos"): `rows` rows of `row_shape` elements of `type`,
// row-major, as raw native bytes. The first axis is the frame (T + 1 rows) or the step (T).
struct InfoColumn {
  enum class Type { kInt8, kUint8, kInt32, kInt64, kFloat32, kFloat64, kBool };
  std::string path;  // under infos/, '/'-separated: "objects/box" is infos/objects/box
  Type type = Type::kFloat64;
  std::vector<size_t> row_shape;  // empty: one element per row
  size_t rows = 0;
  std::vector<uint8_t> bytes;  // rows * row_elements() elements

  static size_t ElementSize(Type type) {
    switch (type) {
      case Type::kInt8:
      case Type::kUint8:
      case Type::kBool:
        return 1;
      case Type::kInt32:
      case Type::kFloat32:
        return 4;
      case Type::kInt64:
      case Type::kFloat64:
        return 8;
    }
    return 0;
  }
  size_t row_elements() const {
    size_t n = 1;
    for (size_t d : row_shape) n *= d;
    return n;
  }
  // Appends one row; `row` has row_elements() elements of the column's type (a bool is 0/1).
  template <typename T>
  void AddRow(std::span<const T> row) {
    const size_t at = bytes.size();
    bytes.resize(at + row.size_bytes());
    if (!row.empty()) std::memcpy(bytes.data() + at, row.data(), row.size_bytes());
    ++rows;
  }
  // Element `i` of the column (row-major) as T, which must be the column's type.
  template <typename T>
  T At(size_t i) const {
    T value;
    std::memcpy(&value, bytes.data() + i * sizeof(T), sizeof(T));
    return value;
  }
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
  std::vector<InfoColumn> infos;      // infos/ beyond world_step and world_episode
  // Extra attributes of the episode group (e.g. the agent's hits and variables).
  std::vector<std::pair<std::string, int64_t>> int_attributes;
  std::vector<std::pair<std::string, std::string>> string_attributes;

  size_t steps() const { return actions.size(); }
};

}  // namespace pong::dataset
