#include "pong/client/observation.h"

#include "pong/client/frame_decoding.h"

namespace pong::client {

p2p::Status Observation::Take(pong::v1::Observation& wire) {
  if (auto s = TakeFrame(*wire.mutable_frame(), frame_bytes_); !s.ok()) return s;
  frame_width_ = static_cast<int>(wire.frame().width());
  frame_height_ = static_cast<int>(wire.frame().height());
  TakeOutcome(wire);
  return p2p::Status::Ok();
}

void Observation::TakeOutcome(const pong::v1::Observation& wire) {
  world_id = wire.world_id();
  reward = wire.reward();
  terminated = wire.terminated();
  truncated = wire.truncated();
  episode = wire.episode();
  step = wire.step();
}

}  // namespace pong::client
