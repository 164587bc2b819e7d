#pragma once

// The Python client's compiled reader of Batch replies: a plain C ABI, loaded with ctypes as
// the ROW_RUNS decoder is (row_runs_decoder.h, pong_client/_native.py). It reads a serialized
// pong.v1.Response that answers a Batch request with one Observation per item straight into
// arrays, one entry per item, and gathers the items' frame data back to back: what
// pong_client otherwise does with pong_pb2 (Response.FromString, then a Python step per item).
//
// It reads the wire format as protobuf does (fields in any order, the last value of a field
// winning, unknown fields skipped) but handles only replies whose every item is an
// Observation. Anything else it declines, and pong_client then parses the reply with pong_pb2,
// which names what is wrong (an error reply or item, a wrong request id or item count, a
// malformed message): an error reply or item; a result count other than `count`; a request id
// other than `request_id`; a submessage given twice (protobuf merges the two); a known field
// with an unexpected wire type; a group; and anything protobuf would fail to parse.
//
// Thread-safety: no state; concurrent calls on distinct outputs are safe.

#include <stdint.h>  // a C header: the ABI is C

#ifdef __cplusplus
extern "C" {
#endif

// Reads `reply` (`size` bytes): when it is a Response with `request_id` holding a BatchReply
// of `count` results, each an Observation, writes them and returns the bytes of frame data
// written (>= 0); else returns -1, with the outputs partly written. Item i's values go to:
// - values[k * count + i], 8 bytes each, for k = 0..8: world_id (uint64), reward (double),
//   episode, step, the frame's width and height, its encoding (the FrameEncoding value as
//   sent; 0 is UNSPECIFIED) and data_size, the bytes of its data (int64 each), and its number
//   (uint64; a ROW_DELTA world's frames are numbered); width, height, encoding, data_size and
//   number are 0 for an item with no frame;
// - flags[i] and flags[count + i]: terminated and truncated (0 or 1);
// - data: the items' frame data back to back, in item order (at most `size` bytes).
int64_t PongBatchReplyRead(const uint8_t* reply, int64_t size, uint64_t request_id, int64_t count,
                           void* values, uint8_t* flags, uint8_t* data);

#ifdef __cplusplus
}  // extern "C"
#endif
