#pragma once

// The one place where pong.v1 messages and world-domain types meet: config overrides to a
// WorldConfig, WorldConfig to its wire form, frames to their wire encodings, actions. Status
// codes map to wire errors in the protocol library (pong/v1/error_codes.h), shared with the
// client.

#include <string>

#include "common/bit_frame.h"
#include "common/status.h"
#include "pong/v1/pong.pb.h"
#include "server/world/world.h"

namespace pong::server {

// Applies the set fields of `overrides` to the defaults. Values that do not fit the domain
// type (e.g. width 2^31) are kInvalidArgument naming the field; ranges are checked later by
// WorldConfig::Validate().
p2p::Result<world::WorldConfig> ConfigFromProto(const pong::v1::WorldConfig& overrides);
// The effective config with every field set.
pong::v1::WorldConfig ConfigToProto(const world::WorldConfig& config);

// The world action for a wire action; kInvalidArgument for UNSPECIFIED or out-of-range values.
p2p::Result<world::Action> ActionFromProto(int wire_action);
pong::v1::Action ActionToProto(world::Action action);

// Encodes `frame` into `wire` (reusing its buffers). `encoding` must be PACKED_BITS or BYTES.
void EncodeFrame(const p2p::BitFrame& frame, pong::v1::FrameEncoding encoding,
                 pong::v1::Frame& wire);

}  // namespace pong::server
