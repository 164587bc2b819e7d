#pragma once

// The Python client's compiled FRAME_ENCODING_ROW_DELTA decoder: a plain C ABI that
// pong_client/_native.py loads with ctypes, as the ROW_RUNS decoder (row_runs_decoder.h). It
// takes a batch of the frames of ROW_DELTA worlds, one per world, onto each world's last frame
// (pong_client/frame_cache.py holds them): a ROW_RUNS key frame replaces its world's frame, a
// ROW_DELTA frame redraws the rows it lists (docs/protocol.md, "Frames and encodings"), when
// its base is the frame held. Each frame is checked whole before anything is drawn, so a
// malformed one leaves its world's frame as it was; the others of the batch are still taken.
//
// Thread-safety: no state; concurrent calls on distinct frames are safe.

#include <stdint.h>  // a C header: the ABI is C

#include "client/python/native/row_runs_decoder.h"

#ifdef __cplusplus
extern "C" {
#endif

// What each frame of a batch is (PongRowDeltaBatch::kinds): the kind of its encoding.
enum PongRowDeltaKind {
  kPongRowDeltaOther = 0,     // neither: not taken (kPongRowDeltaNotAFrame)
  kPongRowDeltaKeyFrame = 1,  // ROW_RUNS: replaces the world's frame
  kPongRowDeltaDelta = 2,     // ROW_DELTA: redraws the rows it lists
};

// The faults of a batch's frame beyond those of ROW_RUNS data (PongRowRunsFault).
enum PongRowDeltaFault {
  kPongRowDeltaPastHeight = 8,  // a listed row at or past the height (PongRowRunsError::row,
                                // values above 2^29 read as 2^29)
  kPongRowDeltaNotAFrame = 9,   // its kind is kPongRowDeltaOther
  kPongRowDeltaOtherSize = 10,  // its width or height is not the world's
  kPongRowDeltaOtherBase = 11,  // a delta whose base (number - 1) is not the frame held
};

// A batch of `count` frames, one per world: frame f is sizes[f] bytes of `data` after frame
// f - 1, of kind kinds[f], widths[f] x heights[f], numbered numbers[f] (Frame.number).
typedef struct PongRowDeltaBatch {
  const uint8_t* data;
  const int64_t* sizes;
  const int32_t* kinds;
  const int64_t* widths;
  const int64_t* heights;
  const uint64_t* numbers;
  int64_t count;
} PongRowDeltaBatch;

// The worlds' frames held as ROW_RUNS data (PongRowDeltaSplice): world f's frame is sizes[f]
// bytes of `data` after world f - 1's, checked ROW_RUNS data of runs[f] runs, numbered
// numbers[f] (0: none held; its data is then any checked data, or none); `bytes` in all.
typedef struct PongRowDeltaHeld {
  uint8_t* data;
  int64_t* sizes;
  int64_t* runs;
  uint64_t* numbers;
  int64_t bytes;
} PongRowDeltaHeld;

// Takes the frames of `batch` (each side of the worlds' frames 1..16384) onto the worlds'
// frames in the PACKED_BITS layout, world f's at frames + f * ceil(width * height / 8),
// numbered numbers[f]. Writes faults[f] for every frame (0, or the PongRowRunsFault or
// PongRowDeltaFault of a frame not taken, its world's frame then unchanged) and numbers[f]
// (the frame's number when it was taken, else 0: the world holds no base), the first bad
// frame's details into `*error` (as PongRowRunsCheck does for a ROW_RUNS frame; for a ROW_DELTA
// frame `row` is the listed row the fault is in, and kPongRowRunsTooShort and TrailingBytes do
// not occur), and returns the number of bad frames.
int64_t PongRowDeltaTake(const PongRowDeltaBatch* batch, int32_t width, int32_t height,
                         uint8_t* frames, uint64_t* numbers, int32_t* faults,
                         PongRowRunsError* error);

// PongRowDeltaTake for frames held as ROW_RUNS data instead: from `held` into `out`, back to
// back: a key frame as it came, a delta's listed rows in place of the held frame's, a frame
// not taken as it was held (numbered 0), out->bytes their total. out->data needs the held
// frames' bytes plus the batch's. The frames in `out` are checked data: PongRowRunsRuns,
// PongRowRunsPixels and PongRowRunsPacked read them.
int64_t PongRowDeltaSplice(const PongRowDeltaBatch* batch, int32_t width, int32_t height,
                           const PongRowDeltaHeld* held, PongRowDeltaHeld* out, int32_t* faults,
                           PongRowRunsError* error);

#ifdef __cplusplus
}  // extern "C"
#endif
