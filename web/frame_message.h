#pragma once

// The binary WebSocket message that carries one streamed frame from pong-web to the page
// (docs/WEB.md, "The WebSocket"): a 48-byte little-endian header, then the frame's data as the
// server sent it, in the world's wire encoding (docs/protocol.md, "Frames and encodings").

#include <cstddef>
#include <cstdint>
#include <string>

#include "pong/v1/pong.pb.h"

namespace pong::web {

// Bytes before the frame data.
inline constexpr size_t kFrameHeaderBytes = 48;
// The first byte of a frame message (a later kind of binary message gets another value).
inline constexpr uint8_t kFrameMessageKind = 1;

// Header layout, byte offsets (all fields little-endian):
//   0 u8 kind (kFrameMessageKind)       1 u8 encoding (pong.v1 FrameEncoding; 0 sent as 1)
//   2 u8 action (pong.v1 Action)        3 u8 flags (bit 0 terminated, bit 1 truncated)
//   4 u16 source (index of --stream)    6 u16 width    8 u16 height    10 u16 zero
//  12 u32 episode                      16 u32 step    20 u32 zero
//  24 u64 world id                     32 f64 reward
//  40 f64 the gateway's receive time, ms since the Unix epoch (for latency measurements)
//
// `frame` must have passed pong::client::DecodeFrame (sides at most 16,384 px, data matching
// its encoding): its data is copied verbatim.
std::string EncodeFrameMessage(uint16_t source, const pong::v1::StreamFrame& frame,
                               double received_ms);

}  // namespace pong::web
