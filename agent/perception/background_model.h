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

  // One frame votes: each of its on-pixels counts once. Visits only the pixels that differ
  // from the previous frame (a wall or a resting paddle costs nothing): a pixel's votes are
  // kept per run of frames in which it stays on or off, and a run's length is known where it
  // ends. The frame must have the model's size (CHECK).
  void Observe(p2p::BitFrameView frame);

  // Frames observed so far.
  int frames() const { return frames_; }
  // How many observed frames had pixel (x, y) on.
  uint32_t on_count(int x, int y) const;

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
  // Whether pixel i was on in the last observed frame (all off before the first).
  bool on_now(size_t i) const;
  // Word w of the frame (as it lies in memory) has become `now`, which differs from
  // previous_[w]: the pixels that changed in it end their runs.
  void Update(size_t w, uint64_t now);

  // The last observed frame's bytes, 64 pixels a word as they lie in memory (the last word
  // padded with 0 after the last pixel).
  std::vector<uint64_t> previous_;
  // Scratch of Observe: the indices of the words that changed.
  std::vector<uint32_t> changed_words_;
  // A pixel's votes, kept together (a pixel that changes touches one cache line).
  struct PixelRuns {
    // The on-frames of its runs of on-frames that have ended (the current one not).
    uint32_t ended_on = 0;
    // The index of the frame that began its current run (of on-frames while it is on; of
    // off-frames while it is off: 1 + the index of the last frame with it on, 0 before any).
    uint32_t run_start = 0;
    // The longest run of off-frames that ended with an on-frame.
    uint32_t longest_off = 0;
  };
  std::vector<PixelRuns> pixels_;
};

}  // namespace bootstrap::perception
