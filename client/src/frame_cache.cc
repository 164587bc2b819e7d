#include "client/src/frame_cache.h"

#include <fmt/format.h>

#include <span>

#include "pong/client/frame_decoding.h"

namespace pong::client {

void FrameCache::Track(uint64_t world_id) { worlds_[world_id].number = 0; }

void FrameCache::Drop(uint64_t world_id) { worlds_.erase(world_id); }

void FrameCache::Forget(uint64_t world_id) {
  if (auto it = worlds_.find(world_id); it != worlds_.end()) it->second.number = 0;
}

void FrameCache::ForgetAll() {
  for (auto& [world, entry] : worlds_) entry.number = 0;
}

bool FrameCache::WantsFullFrame(uint64_t world_id) const {
  const auto it = worlds_.find(world_id);
  return it != worlds_.end() && it->second.number == 0;
}

p2p::Status FrameCache::Take(pong::v1::Observation& wire, Observation& out) {
  const pong::v1::Frame& frame = wire.frame();
  if (frame.number() == 0) return out.Take(wire);
  Entry& entry = worlds_[wire.world_id()];
  // A frame that does not decode: its error, naming the world and what comes next.
  const auto failed = [&wire](const p2p::Status& s) {
    return p2p::Status(s.code(), fmt::format("world {}: {}; the next Step asks a full frame",
                                             wire.world_id(), s.message()));
  };
  const uint64_t held = entry.number;
  entry.number = 0;  // until the frame has decoded
  if (frame.encoding() == pong::v1::FRAME_ENCODING_ROW_DELTA) {
    if (held == 0 || held != frame.number() - 1) {
      return p2p::FailedPrecondition(fmt::format(
          "world {}: frame {} is FRAME_ENCODING_ROW_DELTA against frame {}, but this client "
          "holds {}; the next Step asks a full frame",
          wire.world_id(), frame.number(), frame.number() - 1,
          held == 0 ? std::string("no frame of the world") : fmt::format("frame {}", held)));
    }
    if (entry.width != static_cast<int>(frame.width()) ||
        entry.height != static_cast<int>(frame.height())) {
      return p2p::InvalidArgument(fmt::format(
          "world {}: FRAME_ENCODING_ROW_DELTA frame {} is {} x {}, its base frame {} x {}; the "
          "next Step asks a full frame",
          wire.world_id(), frame.number(), frame.width(), frame.height(), entry.width,
          entry.height));
    }
    if (auto s = ApplyRowDelta(
            frame, std::span(reinterpret_cast<uint8_t*>(entry.frame.data()), entry.frame.size()));
        !s.ok()) {
      return failed(s);
    }
  } else if (auto s = TakeFrame(*wire.mutable_frame(), entry.frame); !s.ok()) {
    return failed(s);
  } else {
    entry.width = static_cast<int>(frame.width());
    entry.height = static_cast<int>(frame.height());
  }
  entry.number = frame.number();
  out.frame_width_ = entry.width;
  out.frame_height_ = entry.height;
  out.frame_bytes_.assign(entry.frame);  // a copy: `out` may be swapped or kept by the caller
  out.TakeOutcome(wire);
  return p2p::Status::Ok();
}

}  // namespace pong::client
