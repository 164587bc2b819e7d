#pragma once

// Decoding pong.v1 frames (Frame messages of observations, streamed frames and the ground
// truth's background) into the packed layout of pong/common/bit_frame.h, whatever the wire
// encoding: PACKED_BITS (the same layout), UNSPECIFIED (meaning PACKED_BITS), BYTES (one byte
// per pixel, packed here) or ROW_RUNS (runs of on pixels per row, proto/pong/v1/pong.proto,
// drawn here); and ROW_DELTA frames (the rows that changed since the world's previous frame)
// applied to that frame.

#include <cstdint>
#include <span>
#include <string>

#include "pong/common/bit_frame.h"
#include "pong/common/status.h"
#include "pong/v1/pong.pb.h"

namespace pong::client {

// Decodes `wire` into `out`, reusing its buffer when the size matches. kInvalidArgument, with
// `out` unchanged, when width or height is 0 or above 16384, when the data size does not fit
// width x height in the encoding, when ROW_RUNS data is malformed (a zero length, a run past
// the width, a varint over 5 bytes, truncated data or bytes after the last row: the message
// names which, and the row), or when the encoding is unknown to this client or is ROW_DELTA
// (which decodes only onto its base frame: ApplyRowDelta).
p2p::Status DecodeFrame(const pong::v1::Frame& wire, p2p::BitFrame& out);

// Decodes `wire` into `packed` (BitFrame's layout: PackedSize(width, height) bytes)
// without copying a PACKED_BITS frame: the two strings are swapped (O(1)), which leaves
// `wire`'s data holding `packed`'s previous buffer for the next message to reuse. A BYTES or
// ROW_RUNS frame is decoded into `packed`; `wire` is left as it was. Errors as DecodeFrame, with
// both strings unchanged.
p2p::Status TakeFrame(pong::v1::Frame& wire, std::string& packed);

// Applies ROW_DELTA `wire` to `base`, the packed frame (BitFrame's layout, PackedSize(width,
// height) bytes) it is a delta against, frame number wire.number() - 1 of the same world (the
// caller checks that it holds that frame): each listed row's bits are cleared and its runs
// drawn; the other rows and the bits of neighbouring rows sharing a byte are kept.
// kInvalidArgument, with `base` unchanged, when width or height is 0 or above 16384, when the
// encoding is not ROW_DELTA, when `base` has another size, or when the data is malformed (what
// ROW_RUNS rejects within a row, and a row past the height: the message names which, the byte
// and the row).
p2p::Status ApplyRowDelta(const pong::v1::Frame& wire, std::span<uint8_t> base);

// Clears `wire` as Clear would, but keeps its frame message and the frame's buffer: proto3's
// Clear deletes a message field, so a reply parsed into a cleared Observation would allocate
// its frame again.
void ClearKeepingFrame(pong::v1::Observation& wire);

}  // namespace pong::client
