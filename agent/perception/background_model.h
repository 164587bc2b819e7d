#pragma once

// The static-world model (paper section II.A, eq. 1): the per-pixel mode of the frames seen
// during the learning period. Active pixels are those that differ from it; ComponentLabeler
// takes the mode as its background and computes frame XOR mode on the packed bits.

#include <cstdint>
#include <vector>

#include "pong/common/bit_frame.h"

namespace bootstrap::perception {

class BackgroundModel {
 public:
  // Counts votes for frames of width x height pixels (both > 0).
  BackgroundModel(int width, int height);

  // One frame votes: each of its on-pixels counts once. Visits only the set bits. The frame
  // must have the model's size (CHECK).
  void Observe(p2p::BitFrameView frame);

  // Frames observed so far.
  int frames() const { return frames_; }
  // How many observed frames had pixel (x, y) on.
  uint32_t on_count(int x, int y) const { return on_counts_[static_cast<size_t>(y) * width_ + x]; }

  // The per-pixel mode: a pixel is on when it was on in strictly more than half of the
  // observed frames (a tie is off). With no frames observed, all off.
  p2p::BitFrame Mode() const;

 private:
  int width_;
  int height_;
  int frames_ = 0;
  std::vector<uint32_t> on_counts_;
};

}  // namespace bootstrap::perception
