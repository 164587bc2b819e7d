#pragma once

// Observation: one frame and the outcome of the step (or reset) that produced it, as the
// client returns them.

#include <cstdint>
#include <span>
#include <string>

#include "pong/common/bit_frame.h"
#include "pong/common/status.h"
#include "pong/v1/pong.pb.h"

namespace pong::client {

class Observation {
 public:
  // The outcome, as the server reported it.
  uint64_t world_id = 0;
  double reward = 0;        // of the step that produced the frame; 0 after a reset
  bool terminated = false;  // the puck left the field: the episode ended
  bool truncated = false;   // the episode hit the step cap
  uint32_t episode = 0;     // 1 for the first episode of a world
  uint32_t step = 0;        // steps into the episode; 0 after a reset

  bool episode_over() const { return terminated || truncated; }

  // The frame in the packed layout of pong/common/bit_frame.h, whatever the wire encoding: a view
  // of storage this Observation owns, valid until the Observation is next written (Take,
  // assignment, a Client::Step into it) or destroyed. Empty (0 x 0) before the first frame.
  p2p::BitFrameView frame() const {
    return p2p::BitFrameView(
        frame_width_, frame_height_,
        std::span(reinterpret_cast<const uint8_t*>(frame_bytes_.data()), frame_bytes_.size()));
  }

  // Replaces this observation with `wire`, taking its frame (pong/client/frame_decoding.h
  // TakeFrame: packed bytes are swapped in without a copy, and `wire` keeps this observation's
  // previous buffer). kInvalidArgument, with this observation unchanged, when the frame does not
  // decode. A FRAME_ENCODING_ROW_DELTA frame does not decode here: it needs the world's
  // previous frame, which a Client keeps (Client::Step decodes it).
  p2p::Status Take(pong::v1::Observation& wire);

 private:
  friend class FrameCache;  // writes a frame it decoded onto the world's previous one
  // The outcome of `wire` (every field but the frame).
  void TakeOutcome(const pong::v1::Observation& wire);

  int frame_width_ = 0;
  int frame_height_ = 0;
  std::string frame_bytes_;  // PackedSize(frame_width_, frame_height_) bytes
};

}  // namespace pong::client
