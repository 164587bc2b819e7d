#pragma once

// The Python client's compiled FRAME_ENCODING_ROW_DELTA decoder: a plain C ABI that
// pong_client/_native.py loads with ctypes, as the ROW_RUNS decoder (row_runs_decoder.h). It
// takes a batch of the frames of ROW_DELTA worlds, one per world, onto each world's last frame
// in the PACKED_BITS layout (pong_client/frame_cache.py holds them): a ROW_RUNS key frame
// replaces its world's frame, a ROW_DELTA frame redraws the rows it lists (docs/protocol.md,
// "Frames and encodings"). Each frame is checked whole before anything is drawn, so a malformed
// one leaves its world's frame as it was; the others of the batch are still taken.
//
// Thread-safety: no state; concurrent calls on distinct frames are safe.

#include <stdint.h>  // a C header: the ABI is C

#include "client/python/native/row_runs_decoder.h"

#ifdef __cplusplus
extern "C" {
#endif

// What each frame of a batch is (`kinds`).
enum PongRowDeltaKind {
  kPongRowDeltaSkip = 0,      // not taken (its world's frame is left as it is)
  kPongRowDeltaKeyFrame = 1,  // ROW_RUNS: replaces the world's frame
  kPongRowDeltaDelta = 2,     // ROW_DELTA: redraws the rows it lists
};

// A ROW_DELTA fault beyond those of ROW_RUNS (PongRowRunsFault): a listed row at or past the
// height (PongRowRunsError::row, values above 2^29 read as 2^29).
enum { kPongRowDeltaPastHeight = 8 };

// Takes the `count` frames of width x height (each side 1..16384) in `data`, frame f being
// sizes[f] bytes after frame f - 1 and of kind kinds[f], onto frames + f * ceil(width * height
// / 8). Writes faults[f] for every frame (0, or the PongRowRunsFault or kPongRowDeltaPastHeight
// of a frame not taken, its world's frame then unchanged), the first bad frame's details into
// `*error` (as PongRowRunsCheck does for a ROW_RUNS frame; for a ROW_DELTA frame `row` is the
// listed row the fault is in, and kPongRowRunsTooShort and TrailingBytes do not occur), and
// returns the number of bad frames.
int64_t PongRowDeltaTake(const uint8_t* data, const int64_t* sizes, const int32_t* kinds,
                         int64_t count, int32_t width, int32_t height, uint8_t* frames,
                         int32_t* faults, PongRowRunsError* error);

// PongRowDeltaTake for frames held as ROW_RUNS data instead: `held` holds each world's frame
// back to back (world f's held_sizes[f] bytes, checked ROW_RUNS data, or 0 bytes for a world
// of which nothing is held, which only a key frame may follow), and `out` gets them after the
// batch, back to back, their sizes in out_sizes: a key frame as it came, a delta's listed rows
// in place of the held frame's, a frame not taken (a skip, a bad frame) as it was held. `out`
// needs the held frames' bytes plus the batch's. Returns the number of bad frames, as
// PongRowDeltaTake.
int64_t PongRowDeltaSplice(const uint8_t* data, const int64_t* sizes, const int32_t* kinds,
                           int64_t count, int32_t width, int32_t height, const uint8_t* held,
                           const int64_t* held_sizes, uint8_t* out, int64_t* out_sizes,
                           int32_t* faults, PongRowRunsError* error);

#ifdef __cplusplus
}  // extern "C"
#endif
