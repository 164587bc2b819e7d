#pragma once

// The static-world model (paper section II.A, eq. 1): the per-pixel mode of the frames seen
// during the learning period, without the pixels that were off for long stretches. Active
// pixels are those that differ from it; ComponentLabeler takes it as its background and
// computes frame XOR background on the packed bits.
//
// Why the stretches: pixel noise flips a static pixel for single frames, independently per
// frame, so a static on-pixel is never off for long; a pixel that a paddle covers while it
// rests against a wall is off for as long as the paddle is away. On a field where the paddle
// spans a third of the height (150 x 100 with 30-row paddles), babbling leaves the rows next
// to a wall covered in more than half of the frames, and the plain mode took them into the
// background (docs/RESULTS.md, robustness).

#include <cstdint>
#include <vector>

#include "pong/common/bit_frame.h"

namespace bootstrap::perception {

class BackgroundModel {
 public:
  // Counts votes for frames of width x height pixels (both > 0); a pixel off for more than
  // `max_off_run` (>= 0) consecutive frames is not background-on (see the file comment).
  BackgroundModel(int width, int height, int max_off_run);

  // One frame votes: each of its on-pixels counts once. Visits only the set bits. The frame
  // must have the model's size (CHECK).
  void Observe(p2p::BitFrameView frame);

  // Frames observed so far.
  int frames() const { return frames_; }
  // How many observed frames had pixel (x, y) on.
  uint32_t on_count(int x, int y) const { return on_counts_[static_cast<size_t>(y) * width_ + x]; }

  // The longest run of consecutive observed frames with pixel (x, y) off, the runs before its
  // first and after its last on-frame included.
  uint32_t longest_off_run(int x, int y) const;

  // The background: a pixel is on when it was on in strictly more than half of the observed
  // frames (a tie is off) and never off for more than max_off_run consecutive frames. With no
  // frames observed, all off.
  p2p::BitFrame Mode() const;

 private:
  int width_;
  int height_;
  uint32_t max_off_run_;
  int frames_ = 0;
  std::vector<uint32_t> on_counts_;
  // Per pixel: 1 + the index of the last frame with it on (0 before any), and the longest run
  // of off frames that ended with an on-frame.
  std::vector<uint32_t> last_on_end_;
  std::vector<uint32_t> longest_off_;
};

}  // namespace bootstrap::perception
