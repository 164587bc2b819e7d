#pragma once

// IndexHashTable: Sutton's tiles3 IHT ("index hash table"). It maps each distinct tile
// coordinate tuple to a dense index 0, 1, 2, ... in order of first appearance, so that only
// the tiles actually visited use memory, and it never overflows:
//
// - While fewer than size() tuples are stored, a new tuple gets the next index (count()).
// - Once size() tuples are stored the table is full: a new tuple is not stored; it gets the
//   index hash(tuple) mod size(), colliding with some stored tuple, and overfull_count()
//   counts these collisions (tiles3 prints "IHT full, starting to allow collisions" on the
//   first). Stored tuples keep their indices. The hash is this module's own (FNV-1a over the
//   coordinates, SplitMix64 finaliser), not Python's, so it is the same on every machine.
//
// All memory is allocated at construction; GetIndex never allocates. Not thread-safe.

#include <array>
#include <cstdint>
#include <span>
#include <vector>

namespace bootstrap::learning {

class IndexHashTable {
 public:
  // Longest coordinate tuple: the tiling number plus up to 7 inputs.
  static constexpr int kMaxCoords = 8;

  // `size` > 0 distinct indices.
  explicit IndexHashTable(int size);

  int size() const { return size_; }
  // Tuples stored so far, <= size().
  int count() const { return count_; }
  // New tuples that arrived after the table was full (each got a colliding index).
  int64_t overfull_count() const { return overfull_count_; }

  // The index in [0, size()) of `coords` (1..kMaxCoords entries, CHECKed), storing it first if
  // it is new and the table is not full.
  int GetIndex(std::span<const int64_t> coords);

 private:
  struct Slot {
    std::array<int64_t, kMaxCoords> key{};
    int length = 0;  // 0 = empty slot
    int index = 0;
  };
  static uint64_t Hash(std::span<const int64_t> coords);

  int size_;
  int count_ = 0;
  int64_t overfull_count_ = 0;
  std::vector<Slot> slots_;  // open addressing, power-of-two capacity >= 2 * size
};

}  // namespace bootstrap::learning
