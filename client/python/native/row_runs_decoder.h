#pragma once

// The Python client's compiled FRAME_ENCODING_ROW_RUNS decoder (and the pixels and runs of
// PACKED_BITS frames, for obs_types "pixels" and "runs"): a plain C ABI that
// pong_client/_native.py loads with ctypes (no Python headers, so it builds and loads wherever
// the package is). It decodes a whole batch of frames of one size at once: `data` holds the
// frames back to back, frame f being sizes[f] bytes after frame f - 1. Each frame is, per row,
// a varint run count, then per run a varint skip from the previous run's end and a varint
// length (docs/protocol.md).
//
// PongRowRunsCheck validates every frame as pong_client's numpy parser does (row_runs.py),
// fault for fault, and counts the runs; the writers then decode checked data into the
// caller's arrays, so a malformed batch leaves them untouched. Python builds the FrameError
// text from a PongRowRunsError (row_runs.py), the same text as the numpy path's.
//
// Thread-safety: no state; concurrent calls on distinct outputs are safe.

#include <stdint.h>  // a C header: the ABI is C

#ifdef __cplusplus
extern "C" {
#endif

// What is wrong with a frame (PongRowRunsError::fault).
enum PongRowRunsFault {
  kPongRowRunsOk = 0,
  kPongRowRunsTooShort = 1,         // fewer bytes than rows (each row takes at least one)
  kPongRowRunsVarintTruncated = 2,  // the frame's last byte continues a varint
  kPongRowRunsVarintTooLong = 3,    // a varint longer than 5 bytes
  kPongRowRunsEndsInsideRow = 4,    // the data ends inside row `row`
  kPongRowRunsTrailingBytes = 5,    // bytes follow the last row
  kPongRowRunsZeroLength = 6,       // run `run` of row `row` has length 0
  kPongRowRunsPastWidth = 7,        // run `run` of row `row` ends at x = `x` > width
};

// The first fault of a batch: in its first bad frame, the fault the numpy parser names first
// (the data's size, then its varints, then where its rows end, then zero lengths, then runs
// past the width).
typedef struct PongRowRunsError {
  int32_t fault;  // a PongRowRunsFault
  int64_t frame;  // the bad frame's index in the batch
  int64_t size;   // its size in bytes
  int64_t row;    // the row, for kPongRowRunsEndsInsideRow, ZeroLength and PastWidth
  int64_t run;    // the run's index in its row, for ZeroLength and PastWidth
  int64_t x;      // where the run ends, for PastWidth (values above 2^29 read as 2^29)
} PongRowRunsError;

// Validates the `count` frames of width x height (each side 1..16384) in `data`. On success
// returns kPongRowRunsOk and writes offsets[0..count] (frame f's runs are offsets[f] ..
// offsets[f + 1] - 1 of the batch); else returns the fault, fills `*error` and leaves the rest
// of `offsets` unspecified.
int32_t PongRowRunsCheck(const uint8_t* data, const int64_t* sizes, int64_t count, int32_t width,
                         int32_t height, int64_t* offsets, PongRowRunsError* error);

// The writers take the data and size of a batch PongRowRunsCheck accepted (anything else is
// undefined behaviour): its frames end where the next begins, so they need no sizes.

// The runs, frame by frame, row by row, left to right: run j lights pixels x[j] .. x[j] +
// length[j] - 1 of row y[j]; each array holds offsets[count] values.
void PongRowRunsRuns(const uint8_t* data, int64_t count, int32_t height, int64_t* y, int64_t* x,
                     int64_t* length);

// The pixels, count x height x width bytes of 0/1 (all written).
void PongRowRunsPixels(const uint8_t* data, int64_t count, int32_t width, int32_t height,
                       uint8_t* pixels);

// The PACKED_BITS layout: count x ceil(height * width / 8) bytes, each frame's pixels row-major,
// most significant bit first, the padding bits 0 (all written).
void PongRowRunsPacked(const uint8_t* data, int64_t count, int32_t width, int32_t height,
                       uint8_t* packed);

// The pixels of `count` frames in the PACKED_BITS layout (`packed`, count x ceil(height * width /
// 8) bytes; the padding bits are ignored), as numpy.unpackbits unpacks them: count x height x
// width bytes of 0/1 (all written).
void PongPackedPixels(const uint8_t* packed, int64_t count, int32_t width, int32_t height,
                      uint8_t* pixels);

// The maximal runs of `count` frames in the PACKED_BITS layout (`packed`, count x
// ceil(height * width / 8) bytes; the padding bits are ignored), as RowRuns.from_packed finds
// them: PongPackedRunsCount writes offsets[0..count] as PongRowRunsCheck does, and
// PongPackedRuns the offsets[count] runs into y, x and length as PongRowRunsRuns does.
void PongPackedRunsCount(const uint8_t* packed, int64_t count, int32_t width, int32_t height,
                         int64_t* offsets);
void PongPackedRuns(const uint8_t* packed, int64_t count, int32_t width, int32_t height, int64_t* y,
                    int64_t* x, int64_t* length);

#ifdef __cplusplus
}  // extern "C"
#endif
