#pragma once

// The one place where pong.v1 messages and world-domain types meet: config overrides to a
// WorldConfig, WorldConfig to its wire form, frames to their wire encodings. Actions
// (pong/v1/action_codec.h) and status codes (pong/v1/error_codes.h) convert in the protocol
// library, shared with the client.

#include <string>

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

// Encodes `frame` into `wire` (reusing its buffers). `encoding` must be PACKED_BITS, BYTES or
// ROW_RUNS.
void EncodeFrame(const p2p::BitFrame& frame, pong::v1::FrameEncoding encoding,
                 pong::v1::Frame& wire);

// Encodes `frame` as FRAME_ENCODING_ROW_RUNS (proto/pong/v1/pong.proto) into `out`, reusing its
// capacity. Scans the packed frame 64 bits at a time and skips all-off (or, inside a run,
// all-on) words, so the cost follows the number of runs, not of pixels.
void EncodeRowRuns(const p2p::BitFrame& frame, std::string& out);

// The most bytes a width x height frame takes in `encoding` (PACKED_BITS, BYTES or ROW_RUNS):
// for ROW_RUNS, height x (width + 6), since a row's run count takes at most 5 bytes and its
// (skip, length) varints at most one byte per pixel they cover plus one for a first skip of 0.
uint64_t MaxEncodedFrameBytes(uint64_t width, uint64_t height, pong::v1::FrameEncoding encoding);

}  // namespace pong::server
