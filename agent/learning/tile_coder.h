#pragma once

// TileCoder: tile coding (CMAC) with the semantics of Sutton's tiles3
// (http://incompleteideas.net/tiles/tiles3.html), the baseline of paper Fig. 6 right.
//
// Inputs are first scaled to tile units, f_k = input_k / tile_width_k. Then, as tiles3:
//   q_k = floor(f_k * num_tilings)
//   for tiling t in 0 .. num_tilings - 1:
//     coords = (t, floor((q_0 + t * 1) / num_tilings), floor((q_1 + t * 3) / num_tilings), ...)
//     tile_t = IHT.GetIndex(coords)
// i.e. the tilings are displaced from one another by 1/num_tilings of a tile times the odd
// numbers (1, 3, 5, ...) per dimension, and every division is a floor division, so negative
// inputs tile like positive ones (-0.1 and 0.1 fall in different tiles of tiling 0). The
// indices come from an IndexHashTable, which never overflows (see index_hash_table.h).
//
// A learner over these tiles should use alpha / num_tilings as its step size (tiles3's
// advice, so that a full update moves the value by about alpha); TileCodingAgent does.
// Allocation-free per call. Not thread-safe.

#include <span>
#include <vector>

#include "agent/learning/active_features.h"
#include "agent/learning/index_hash_table.h"
#include "pong/common/status.h"

namespace bootstrap::learning {

struct TileCoderConfig {
  int num_tilings = 8;              // tilings, >= 1 (tiles3 advises a power of two)
  std::vector<double> tile_widths;  // one per input, in the input's units, > 0
  int memory_size = 4096;           // IHT size: distinct tile indices, >= num_tilings

  p2p::Status Validate() const;
};

class TileCoder {
 public:
  // `config` must be valid (CHECKed); the number of inputs is tile_widths.size(), 1..7.
  explicit TileCoder(TileCoderConfig config);

  int num_inputs() const { return static_cast<int>(config_.tile_widths.size()); }
  int num_tilings() const { return config_.num_tilings; }
  // Number of distinct feature indices (the IHT size).
  int num_features() const { return config_.memory_size; }
  const IndexHashTable& table() const { return table_; }

  // A buffer for one state's tiles (capacity num_tilings()).
  ActiveFeatures MakeBuffer() const { return ActiveFeatures(num_tilings()); }
  // Fills `out` with one tile index per tiling for `inputs` (num_inputs() finite values,
  // CHECKed), in tiling order.
  void Tiles(std::span<const double> inputs, ActiveFeatures& out);

 private:
  TileCoderConfig config_;
  IndexHashTable table_;
  std::vector<int64_t> quantized_;  // q_k, reused
  std::vector<int64_t> coords_;     // one tiling's tuple, reused
};

}  // namespace bootstrap::learning
