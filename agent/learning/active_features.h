#pragma once

// ActiveFeatures: the indices of the binary features that are on in one state (the paper's
// QF_s for qualitative features, the tiles for tile coding). Fixed capacity chosen once, so
// filling it every step never allocates. Value type; copying copies the indices.

#include <algorithm>
#include <span>
#include <vector>

#include "pong/common/check.h"

namespace bootstrap::learning {

class ActiveFeatures {
 public:
  ActiveFeatures() = default;
  // Room for `capacity` indices.
  explicit ActiveFeatures(int capacity) : indices_(static_cast<size_t>(capacity)) {}

  int capacity() const { return static_cast<int>(indices_.size()); }
  int size() const { return size_; }
  bool empty() const { return size_ == 0; }
  std::span<const int> indices() const { return {indices_.data(), static_cast<size_t>(size_)}; }

  void Clear() { size_ = 0; }
  // Appends a feature index; more than capacity() is a bug (CHECKed).
  void Add(int index) {
    P2P_CHECK(size_ < capacity());
    indices_[static_cast<size_t>(size_++)] = index;
  }
  // Copies `other`'s indices into this one's storage (capacity must suffice; no allocation).
  void CopyFrom(const ActiveFeatures& other) {
    P2P_CHECK(other.size_ <= capacity());
    std::copy_n(other.indices_.begin(), other.size_, indices_.begin());
    size_ = other.size_;
  }

 private:
  std::vector<int> indices_;
  int size_ = 0;
};

}  // namespace bootstrap::learning
