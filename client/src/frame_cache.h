#pragma once

// FrameCache: the last frame of each FRAME_ENCODING_ROW_DELTA world of one Client, and its
// number, internal to pong::client. A ROW_DELTA world's Step frame lists only the rows that
// changed since the world's previous reply frame (proto/pong/v1/pong.proto): the cache applies
// it to the frame it holds and hands out a copy, so an Observation can be swapped or kept
// without touching the base. A world whose base is lost (a failed or abandoned reply, a delta
// that does not apply, a reconnect) holds nothing until a key frame comes: its next Step asks
// one (Step.full_frame). No allocation once each world has its frame. Not thread-safe.

#include <cstdint>
#include <string>
#include <unordered_map>

#include "pong/client/observation.h"
#include "pong/common/status.h"
#include "pong/v1/pong.pb.h"

namespace pong::client {

class FrameCache {
 public:
  // A world created with FRAME_ENCODING_ROW_DELTA: its first Step asks a full frame unless a
  // Reset's key frame came first.
  void Track(uint64_t world_id);
  // The world is closed: its entry goes.
  void Drop(uint64_t world_id);
  // The world's reply was lost or failed: its next Step asks a full frame.
  void Forget(uint64_t world_id);
  // Every world's (a reconnect, every reply in flight lost).
  void ForgetAll();
  // Whether world `world_id` is a ROW_DELTA world of which nothing is held.
  bool WantsFullFrame(uint64_t world_id) const;

  // Reads `wire` into `out` as Observation::Take does, through the world's held frame when
  // the frame is numbered (a ROW_DELTA world's): a key frame replaces the held one, a delta is
  // applied to it; `out` gets a copy. An unnumbered frame is taken directly. On error `out`
  // is unchanged and the world holds nothing (its next Step asks a full frame): a delta whose
  // base is not the held frame is kFailedPrecondition naming both numbers; one that does not
  // decode kInvalidArgument.
  p2p::Status Take(pong::v1::Observation& wire, Observation& out);

 private:
  struct Entry {
    uint64_t number = 0;  // of the frame held; 0 = none
    int width = 0;
    int height = 0;
    std::string frame;  // PackedSize(width, height) bytes when number > 0
  };
  std::unordered_map<uint64_t, Entry> worlds_;
};

}  // namespace pong::client
