#pragma once

// The one place where pong.v1 messages and world-domain types meet: config overrides to a
// WorldConfig, WorldConfig to its wire form, frames to their wire encodings. Actions
// (pong/v1/action_codec.h) and status codes (pong/v1/error_codes.h) convert in the protocol
// library, shared with the client.

#include <cstdint>
#include <string>
#include <vector>

#include "pong/common/bit_frame.h"
#include "pong/common/status.h"
#include "pong/v1/action_codec.h"
#include "pong/v1/pong.pb.h"
#include "server/world/world.h"

namespace pong::server {

// Applies the set fields of `overrides` to the defaults. Values that do not fit the domain
// type (e.g. width 2^31) are kInvalidArgument naming the field; ranges are checked later by
// WorldConfig::Validate().
p2p::Result<world::WorldConfig> ConfigFromProto(const pong::v1::WorldConfig& overrides);
// The effective config with every field set.
pong::v1::WorldConfig ConfigToProto(const world::WorldConfig& config);

// Actions convert in the protocol library, shared with the client (pong/v1/action_codec.h).
using pong::v1::ActionFromProto;
using pong::v1::ActionToProto;

// Encodes `frame` into `wire` (reusing its buffers), with no number. `encoding` must be
// PACKED_BITS, BYTES or ROW_RUNS.
void EncodeFrame(const p2p::BitFrame& frame, pong::v1::FrameEncoding encoding,
                 pong::v1::Frame& wire);

// Encodes `frame` as FRAME_ENCODING_ROW_RUNS (proto/pong/v1/pong.proto) into `out`, reusing its
// capacity. Scans the packed frame 64 bits at a time and skips all-off (or, inside a run,
// all-on) words, so the cost follows the number of runs, not of pixels.
void EncodeRowRuns(const p2p::BitFrame& frame, std::string& out);

// What a world knows of the frame it hands an encoder: the frame's number among the world's
// rendered frames and the rows outside which it equals the frame numbered one less
// (world::World::frames_rendered and RedrawnRows). An encoder whose base is that previous frame
// compares only those rows; the bytes it writes are the same either way. The default, number 0,
// says nothing: every row is compared.
struct FrameChanges {
  uint64_t number = 0;
  world::World::RowRanges redrawn;

  static FrameChanges Of(const world::World& world) {
    return {world.frames_rendered(), world.RedrawnRows()};
  }
};

// Encodes the successive frames of one world as FRAME_ENCODING_ROW_RUNS, byte for byte as
// EncodeRowRuns, at the cost of what changed: it keeps the last frame it encoded (its base) and
// that encoding, compares the new frame with it 2048 pixels at a time (then 512, then 64 where
// they differ), only in the rows the world redrew when told them (FrameChanges), encodes again
// only the rows that differ and copies the others' bytes (a Pong frame changes in a few rows a
// step). Or as FRAME_ENCODING_ROW_DELTA against the base: only the rows
// that differ, encoded. The base is whatever it was last given: a ROW_DELTA world's replies alone
// go through it, so that the base of a reply's delta is the previous reply's frame. Holds one
// packed frame, one encoded frame, a row's offset per row and, for deltas, 4 bytes per 64 bytes of
// a packed frame. Once warm (a frame of the same size encoded before), encoding allocates nothing
// but what `out` lacks.
class RowRunEncoder {
 public:
  // Encodes `frame` as ROW_RUNS into `out` (reusing its capacity); `frame` becomes the base.
  // After an EncodeDelta the whole frame is encoded (the cost of EncodeRowRuns). `changes`
  // (above) may spare comparing most of the frame with the base.
  void Encode(const p2p::BitFrame& frame, std::string& out, const FrameChanges& changes = {});
  // Encodes `frame` as FRAME_ENCODING_ROW_DELTA data (proto/pong/v1/pong.proto) against the base
  // into `out`: each row whose pixels differ, in increasing order, as its varint skip then its
  // ROW_RUNS bytes; empty when nothing changed. `frame` then becomes the base. Requires a base of
  // the same width and height (a bug otherwise: aborts). `changes` as for Encode.
  void EncodeDelta(const p2p::BitFrame& frame, std::string& out, const FrameChanges& changes = {});
  // Whether there is a base of `width` x `height` for EncodeDelta.
  bool HoldsBase(int width, int height) const {
    return width == base_.width() && height == base_.height();
  }
  // The last frame encoded (an empty frame before the first).
  const p2p::BitFrame& base() const { return base_; }

 private:
  p2p::BitFrame base_;              // the last frame encoded
  bool encoded_current_ = false;    // encoded_ and row_ends_ are base_'s (no EncodeDelta since)
  std::string encoded_;             // the ROW_RUNS encoding of the last frame Encode encoded
  std::vector<uint32_t> row_ends_;  // where each of its rows ends in encoded_
  std::vector<uint32_t> changed_;   // EncodeDelta's: the offsets of the 64-byte blocks that differ
  uint64_t base_number_ = 0;        // FrameChanges::number of the base; 0 = not known

  // Whether `changes` are of the frame right after the base; their frame is the base's next.
  bool Follows(const FrameChanges& changes);
};

// Encodes `frame` into `wire` as EncodeFrame does, ROW_RUNS with `row_runs` (the world's).
// `encoding` must be PACKED_BITS, BYTES or ROW_RUNS; a ROW_DELTA world's frames go through
// EncodeDeltaFrame.
void EncodeFrame(const p2p::BitFrame& frame, pong::v1::FrameEncoding encoding,
                 RowRunEncoder& row_runs, pong::v1::Frame& wire, const FrameChanges& changes = {});

// Encodes a ROW_DELTA world's frame `frame` numbered `number` into `wire`: a key frame (encoding
// ROW_RUNS) when `key` or when `row_runs` holds no base of its size, else ROW_DELTA data against
// the frame `row_runs` encoded last, which must be the world's frame numbered `number` - 1.
void EncodeDeltaFrame(const p2p::BitFrame& frame, uint64_t number, bool key,
                      RowRunEncoder& row_runs, pong::v1::Frame& wire,
                      const FrameChanges& changes = {});

// The most bytes a width x height frame takes in `encoding` (PACKED_BITS, BYTES, ROW_RUNS or
// ROW_DELTA): for ROW_RUNS, height x (width + 6), since a row's run count takes at most 5 bytes
// and its (skip, length) varints at most one byte per pixel they cover plus one for a first skip
// of 0; for ROW_DELTA, height x (width + 11), every row listed with a skip of at most 5 bytes
// (a key frame, ROW_RUNS, is smaller).
uint64_t MaxEncodedFrameBytes(uint64_t width, uint64_t height, pong::v1::FrameEncoding encoding);

}  // namespace pong::server
