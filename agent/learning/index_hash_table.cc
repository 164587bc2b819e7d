#include "agent/learning/index_hash_table.h"

#include <algorithm>
#include <bit>

#include "pong/common/check.h"
#include "pong/common/rng.h"

namespace bootstrap::learning {

IndexHashTable::IndexHashTable(int size) : size_(size) {
  P2P_CHECK(size > 0);
  // Load factor <= 1/2 keeps linear probing short.
  slots_.resize(std::bit_ceil(2 * static_cast<size_t>(size)));
}

uint64_t IndexHashTable::Hash(std::span<const int64_t> coords) {
  uint64_t h = 0xcbf29ce484222325ULL;
  for (int64_t c : coords) {
    auto u = static_cast<uint64_t>(c);
    for (int byte = 0; byte < 8; ++byte) {
      h ^= (u >> (8 * byte)) & 0xff;
      h *= 0x100000001b3ULL;
    }
  }
  return p2p::SplitMix64(h);
}

int IndexHashTable::GetIndex(std::span<const int64_t> coords) {
  P2P_CHECK(!coords.empty() && coords.size() <= static_cast<size_t>(kMaxCoords));
  const uint64_t h = Hash(coords);
  const size_t mask = slots_.size() - 1;
  const int length = static_cast<int>(coords.size());
  for (size_t probe = h & mask;; probe = (probe + 1) & mask) {
    Slot& slot = slots_[probe];
    if (slot.length == 0) {
      if (count_ >= size_) {
        ++overfull_count_;
        return static_cast<int>(h % static_cast<uint64_t>(size_));
      }
      std::copy(coords.begin(), coords.end(), slot.key.begin());
      slot.length = length;
      slot.index = count_++;
      return slot.index;
    }
    if (slot.length == length && std::equal(coords.begin(), coords.end(), slot.key.begin())) {
      return slot.index;
    }
  }
}

}  // namespace bootstrap::learning
